#include "apps/bench_report.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace ir2l::apps {

using nlohmann::json;

Figure make_figure(FigureGroup group, const std::string& key, std::vector<std::string> json_path, double fast,
                   double plain, double fraction, const std::string& limit, const std::string& fraction_name,
                   const std::string& label) {
  Figure f;
  f.group = group;
  f.key = key;
  f.json_path = std::move(json_path);
  f.fast = fast;
  f.plain = plain;
  f.ratio = ratio_of(fast, plain);
  f.fraction = fraction;
  f.limit = limit;
  f.fraction_name = fraction_name;
  f.label = label;
  return f;
}

void BenchReport::add(Figure f) {
  for (Figure& g : figures)
    if (g.key == f.key) {
      g = std::move(f);
      return;
    }
  figures.push_back(std::move(f));
}

const Figure& BenchReport::at(const std::string& key) const {
  for (const Figure& f : figures)
    if (f.key == key) return f;
  throw std::out_of_range("bench report: no figure '" + key + "'");
}

std::vector<const Figure*> BenchReport::ordered() const {
  std::vector<const Figure*> out;
  for (const Figure& f : figures) out.push_back(&f);
  // env and training entries are objects keyed by task / size in the JSON report, which lists them
  // by name; the CSV and the text follow it. The other groups keep the order they were measured in.
  auto sort_key = [](const Figure* f) {
    const bool by_name = f->group == FigureGroup::env || f->group == FigureGroup::training;
    return std::make_tuple(static_cast<int>(f->group), by_name ? f->key : std::string());
  };
  std::stable_sort(out.begin(), out.end(), [&](const Figure* a, const Figure* b) { return sort_key(a) < sort_key(b); });
  return out;
}

json render_json(const BenchReport& r) {
  json j = r.meta;
  for (const Figure& f : r.figures) {
    json* e = &j;
    for (const std::string& p : f.json_path) e = &(*e)[p];
    (*e)[f.fast_name] = f.fast;
    (*e)[f.plain_name] = f.plain;
    (*e)[f.ratio_name] = f.ratio;
    (*e)[f.fraction_name] = f.fraction;
    e->update(f.extra);
  }
  return j;
}

// one row per figure: what, fast, plain, ratio, fraction of its limit, the limit's name
void render_csv(const BenchReport& r, std::ostream& o) {
  const json& m = r.meta.at("machine");
  const int threads = m.at("threads").get<int>();
  const std::string cpu = m.at("cpu").get<std::string>();
  o << "figure,fast,plain,ratio,fraction_of_limit,limit,threads,cpu\n";
  for (const Figure* f : r.ordered())  // numbers as the JSON report writes them
    o << f->key << "," << json(f->fast) << "," << json(f->plain) << "," << json(f->ratio) << "," << json(f->fraction)
      << "," << f->limit << "," << threads << ",\"" << cpu << "\"\n";
}

namespace {

void print_line(const Figure& f) {
  std::printf("%-44s %14.4g %14.4g %7.*fx %11.1f%%%s\n", f.label.c_str(), f.fast, f.plain, f.ratio_digits, f.ratio,
              100 * f.fraction, f.text_suffix.c_str());
}

void print_bf16_header(const json& b) {
  std::printf("BF16 (%s; available:", b["path"].get<std::string>().c_str());
  for (const auto& p : b["paths_available"]) std::printf(" %s", p.get<std::string>().c_str());
  std::printf("); peak %.0f GFLOP/s (%s)\n", b["peak_gflops"].get<double>(),
              b["peak_source"].get<std::string>().c_str());
  std::printf("%-44s %14s %14s %8s %12s\n", "figure (bf16)", "bf16", "fp32 same run", "ratio", "of peak");
}

}  // namespace

void render_text(const BenchReport& r) {
  const json& m = r.meta.at("machine");
  std::printf("machine: %s, %d threads; FMA peak %.0f GFLOP/s; memory bandwidth %.1f GB/s; load %.1f -> %.1f\n",
              m["cpu"].get<std::string>().c_str(), m["threads"].get<int>(), m["fma_peak_gflops"].get<double>(),
              m["memory_bandwidth_gbytes_per_s"].get<double>(), r.meta["load_average_start"].get<double>(),
              r.meta["load_average_end"].get<double>());
  if (r.meta.contains("warnings"))
    for (const json& w : r.meta["warnings"]) std::printf("warning: %s\n", w.get<std::string>().c_str());
  std::printf("%-44s %14s %14s %8s %12s\n", "figure", "fast", "plain twin", "ratio", "of limit");
  const std::vector<const Figure*> figures = r.ordered();
  for (const FigureGroup g :
       {FigureGroup::env, FigureGroup::kernel, FigureGroup::bf16, FigureGroup::training, FigureGroup::logging}) {
    if (g == FigureGroup::bf16 && r.meta.contains("bf16")) print_bf16_header(r.meta["bf16"]);
    for (const Figure* f : figures)
      if (f->group == g) print_line(*f);
    if (g == FigureGroup::bf16 && r.meta.contains("bf16") && r.meta["bf16"].contains("paper_update")) {
      const json& p = r.meta["bf16"]["paper_update"];
      std::printf("%-44s %13.1fs %13.1fs %7.2fx\n", "one paper update (216k samples), bf16 wide",
                  p["bf16_wide_s"].get<double>(), p["fp32_paper_s"].get<double>(), p["ratio"].get<double>());
    }
    if (g == FigureGroup::logging && r.meta.contains("hdf5_logging"))
      std::printf("%-44s %14.4g %14.4g %8s %12s\n", "HDF5 write MB/s (random policy) vs plain write",
                  r.at("hdf5_logged_steps_per_s_random_policy").extra.at("write_mbytes_per_s").get<double>(),
                  r.meta["hdf5_logging"]["plain_write_mbytes_per_s"].get<double>(), "-", "-");
  }
  std::printf(
      "(env: of memory bandwidth, bytes moved per step / measured triad bandwidth; kernels: of the "
      "measured FMA peak; training: rollout + PPO update of a Task Goal policy, network FLOPs of the FMA peak; HDF5: "
      "the "
      "twin is the same rollout without logging, the limit a plain sequential write of as many bytes)\n");
}

void bench_progress(const std::string& what) {
  std::fprintf(stderr, "\r\033[K[bench] %s", what.c_str());
  std::fflush(stderr);
}

}  // namespace ir2l::apps
