#include "io/metrics_writer.h"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "io/h5.h"

namespace ir2l::io {
namespace {

constexpr int64_t kMetricsSchemaVersion = 1;
constexpr const char* kSchemaName = "ir2l-metrics";

}  // namespace

std::vector<double> MetricsTable::column(const std::string& name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  if (it == columns.end()) throw MetricsError("no column '" + name + "'");
  const auto c = static_cast<std::size_t>(it - columns.begin());
  std::vector<double> v(rows());
  for (std::size_t r = 0; r < v.size(); ++r) v[r] = values[r * columns.size() + c];
  return v;
}

void MetricsTable::truncate(std::size_t keep) {
  if (keep < rows()) values.resize(keep * columns.size());
}

MetricsTable read_metrics(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw MetricsError(path + ": no such file");
  File f;
  try {
    try {
      f = File(path, FileMode::read_only);
    } catch (const H5Error&) {
      f = File(path, FileMode::read_only_swmr);  // a killed writer's file: as of its last flush
    }
  } catch (const H5Error&) {
    throw MetricsError(path + ": not an HDF5 file (or unreadable)");
  }
  MetricsTable t;
  try {
    if (!f.has_attribute("schema") || f.string_attribute("schema") != kSchemaName)
      throw MetricsError(path + ": not a metrics file (no schema '" + std::string(kSchemaName) + "')");
    if (f.int_attribute("schema_version") != kMetricsSchemaVersion)
      throw MetricsError(path + ": metrics schema version " + std::to_string(f.int_attribute("schema_version")) +
                         ", this build reads version " + std::to_string(kMetricsSchemaVersion));
    const Dataset ds = f.open_dataset("progress");
    t.columns = nlohmann::json::parse(ds.string_attribute("columns")).get<std::vector<std::string>>();
    const auto shape = ds.shape();
    if (shape.size() != 2 || shape[1] != t.columns.size())
      throw MetricsError(path + ": dataset 'progress' does not have one column per name in 'columns'");
    const auto committed = static_cast<hsize_t>(std::max<int64_t>(0, f.int_attribute("committed_rows")));
    t.values = ds.read<double>(std::min(committed, shape[0]));
  } catch (const H5Error& e) {
    throw MetricsError(e.what());
  } catch (const nlohmann::json::exception&) {
    throw MetricsError(path + ": attribute 'columns' is not a JSON array of names");
  }
  return t;
}

struct MetricsWriter::Impl {
  std::string path;
  std::size_t cols = 0;
  File file;
  Dataset ds;
  int64_t rows = 0;

  // rows on disk, then the committed count (two flushes: see the header)
  void write(const double* data, std::size_t n) {
    if (n > 0) {
      ds.append_rows(n, data, H5T_NATIVE_DOUBLE);
      file.flush();
    }
    rows += static_cast<int64_t>(n);
    file.set_attribute("committed_rows", rows);
    file.flush();
  }
};

MetricsWriter::MetricsWriter(const std::string& path, const std::vector<std::string>& columns,
                             const MetricsTable& initial, const std::string& config, const std::string& git_revision)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.path = path;
  s.cols = columns.size();
  if (columns.empty()) throw MetricsError(path + ": no columns");
  if (!initial.columns.empty() && initial.columns != columns)
    throw MetricsError(path + ": the rows to keep have other columns than this run's");
  const std::string tmp = path + ".tmp";
  try {
    s.file = File(tmp, FileMode::create_truncate);
    s.file.set_attribute("schema", std::string(kSchemaName));
    s.file.set_attribute("schema_version", kMetricsSchemaVersion);
    s.file.set_attribute("config", config);
    s.file.set_attribute("git_revision", git_revision);
    s.file.set_attribute("committed_rows", int64_t{0});
    DatasetOptions o;
    o.chunk_rows = 64;
    s.ds = s.file.create_dataset("progress", H5T_NATIVE_DOUBLE, {static_cast<hsize_t>(s.cols)}, o);
    s.ds.set_attribute("columns", nlohmann::json(columns).dump());
    s.ds.set_attribute("description",
                       std::string("one row per update, the columns of progress.csv (docs/TRAINING.md)"));
    s.file.start_swmr_write();
    s.write(initial.values.data(), initial.rows());
  } catch (const H5Error& e) {
    std::error_code ec;
    s.ds = Dataset();
    s.file = File();
    std::filesystem::remove(tmp, ec);
    throw MetricsError(path + ": cannot write (" + e.what() + ")");
  }
  // in place only once it holds every initial row: a reader never sees a half-built file
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    s.ds = Dataset();
    s.file = File();
    std::filesystem::remove(tmp, ec);
    throw MetricsError(path + ": cannot write (" + ec.message() + ")");
  }
}

MetricsWriter::~MetricsWriter() {
  Impl& s = *impl_;
  s.ds = Dataset();
  try {
    s.file.close();
  } catch (const std::exception&) {
  }
}

void MetricsWriter::append(const std::vector<double>& row) {
  Impl& s = *impl_;
  if (row.size() != s.cols)
    throw MetricsError(s.path + ": a row of " + std::to_string(row.size()) + " values for " + std::to_string(s.cols) +
                       " columns");
  try {
    s.write(row.data(), 1);
  } catch (const H5Error& e) {
    throw MetricsError(s.path + ": cannot append a row (" + e.what() + ")");
  }
}

int64_t MetricsWriter::rows() const { return impl_->rows; }

}  // namespace ir2l::io
