// metrics.h5: a training run's per-update metrics (the columns of progress.csv), beside
// progress.csv. One 2-D float64 dataset `progress` [rows, columns], one row per update, with the
// column names in its attribute `columns` (JSON array); schema in docs/HDF5.md.
//
// Crash safety as the rollout files: the file is built under a temporary name, switched to SWMR
// write mode and renamed into place, so it is readable at every instant after that. Each append
// writes the row and sets the extent, H5Fflush, then updates the root attribute `committed_rows`,
// H5Fflush again; readers trust the first `committed_rows` rows.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace ir2l::io {

struct MetricsError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// the committed rows of a metrics file (or of progress.csv), row-major
struct MetricsTable {
  std::vector<std::string> columns;
  std::vector<double> values;
  std::size_t rows() const { return columns.empty() ? 0 : values.size() / columns.size(); }
  // one column by name; throws MetricsError when absent
  std::vector<double> column(const std::string& name) const;
  // keeps the first `rows` rows
  void truncate(std::size_t rows);
};

// reads metrics.h5 (a file whose writer was killed is opened in SWMR read mode); throws
// MetricsError("<file>: <what>") when it cannot be read or is not a metrics file
MetricsTable read_metrics(const std::string& path);

class MetricsWriter {
 public:
  // writes `path` anew holding the rows of `initial` (its columns, if any, must equal `columns`);
  // `config` is stored as the root attribute `config` (the run's resolved config)
  MetricsWriter(const std::string& path, const std::vector<std::string>& columns, const MetricsTable& initial,
                const std::string& config, const std::string& git_revision);
  ~MetricsWriter();
  MetricsWriter(const MetricsWriter&) = delete;
  MetricsWriter& operator=(const MetricsWriter&) = delete;

  // one row (one value per column), flushed before it returns
  void append(const std::vector<double>& row);
  std::int64_t rows() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ir2l::io
