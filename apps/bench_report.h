// ir2l bench's report: one table of figures, collected as the measurements run, and the three
// renderers that read it (the JSON report, the CSV file, the text table). A figure is one rate beside
// its twin and its limit; the report's other values (machine, workload, the BF16 unit, the HDF5
// workload) sit in `meta`, placed as they are in the JSON report.
#pragma once

#include <algorithm>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

namespace ir2l::apps {

// the sections of the report, in the order of the CSV rows and the text lines
enum class FigureGroup { env, kernel, bf16, training, logging };

struct Figure {
  FigureGroup group = FigureGroup::kernel;
  std::string key;                                      // the CSV's first column; unique in the table
  std::vector<std::string> json_path;                   // where its entry sits in the JSON report
  double fast = 0, plain = 0, ratio = 0, fraction = 0;  // fraction: of its limit
  std::string limit;                                    // the CSV's limit column
  // the JSON entry's names of the four figures
  std::string fast_name = "fast", plain_name = "plain", ratio_name = "ratio", fraction_name;
  nlohmann::json extra = nlohmann::json::object();  // the JSON entry's further values
  std::string label;                                // the text line's label
  int ratio_digits = 1;                             // the text line's decimals of the ratio
  std::string text_suffix;                          // appended to the text line
};

// fast / plain, 0 where the twin gave nothing
inline double ratio_of(double fast, double plain) { return plain > 0 ? fast / plain : 0.0; }

// the median of repeats (the upper one of an even count)
inline double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// a figure with the JSON's default names of fast and plain, ratio = ratio_of(fast, plain)
Figure make_figure(FigureGroup group, const std::string& key, std::vector<std::string> json_path, double fast,
                   double plain, double fraction, const std::string& limit, const std::string& fraction_name,
                   const std::string& label);

struct BenchReport {
  nlohmann::json meta = nlohmann::json::object();
  std::vector<Figure> figures;

  // a figure with the key of one already in the table replaces it
  void add(Figure f);
  const Figure& at(const std::string& key) const;  // throws std::out_of_range
  // the figures in report order: by group; env and training by key (as the JSON object lists them)
  std::vector<const Figure*> ordered() const;
};

nlohmann::json render_json(const BenchReport& r);
void render_csv(const BenchReport& r, std::ostream& o);
void render_text(const BenchReport& r);  // to stdout

// the progress line on stderr
void bench_progress(const std::string& what);

}  // namespace ir2l::apps
