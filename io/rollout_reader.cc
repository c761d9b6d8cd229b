#include "io/rollout_reader.h"

#include <filesystem>

#include "io/h5.h"

namespace ir2l::io {

struct RolloutFile::Impl {
  File file;
  std::string path;
  // the committed rows of `name` (of a dataset with `stored` rows): scene/episodes/* is written
  // whole once the rollout is complete
  hsize_t rows_of(const std::string& name, hsize_t stored) const {
    if (name.rfind("scene/episodes/", 0) == 0) return stored;
    return static_cast<hsize_t>(name.rfind("episodes/", 0) == 0 ? owner->episodes_ : owner->transitions_);
  }
  const RolloutFile* owner = nullptr;
  template <typename T>
  std::vector<T> read(const std::string& name) const {
    try {
      Dataset d = file.open_dataset(name);
      const hsize_t want = rows_of(name, d.rows());
      if (d.rows() < want)
        throw RolloutError(path + ": dataset '" + name + "' holds " + std::to_string(d.rows()) +
                           " rows, fewer than the " + std::to_string(want) + " committed");
      return d.read<T>(want);
    } catch (const H5Error& e) {
      throw RolloutError(e.what());
    }
  }
};

RolloutFile::RolloutFile() : impl_(std::make_unique<Impl>()) {}
RolloutFile::~RolloutFile() = default;
RolloutFile::RolloutFile(RolloutFile&& o) noexcept
    : impl_(std::move(o.impl_)),
      schema_version_(o.schema_version_),
      transitions_(o.transitions_),
      episodes_(o.episodes_),
      complete_(o.complete_),
      swmr_(o.swmr_) {
  if (impl_) impl_->owner = this;
}
RolloutFile& RolloutFile::operator=(RolloutFile&& o) noexcept {
  impl_ = std::move(o.impl_);
  schema_version_ = o.schema_version_;
  transitions_ = o.transitions_;
  episodes_ = o.episodes_;
  complete_ = o.complete_;
  swmr_ = o.swmr_;
  if (impl_) impl_->owner = this;
  return *this;
}

std::string RolloutFile::config() const { return impl_->file.string_attribute("config"); }
std::string RolloutFile::git_revision() const { return impl_->file.string_attribute("git_revision"); }
std::string RolloutFile::observation_layout() const { return impl_->file.string_attribute("observation_layout"); }

std::vector<float> RolloutFile::read_float(const std::string& name) const { return impl_->read<float>(name); }
std::vector<double> RolloutFile::read_double(const std::string& name) const { return impl_->read<double>(name); }
std::vector<int32_t> RolloutFile::read_int32(const std::string& name) const { return impl_->read<int32_t>(name); }
std::vector<int64_t> RolloutFile::read_int64(const std::string& name) const { return impl_->read<int64_t>(name); }
std::vector<uint8_t> RolloutFile::read_uint8(const std::string& name) const { return impl_->read<uint8_t>(name); }
std::vector<uint64_t> RolloutFile::read_uint64(const std::string& name) const { return impl_->read<uint64_t>(name); }

std::vector<uint64_t> RolloutFile::shape(const std::string& name) const {
  try {
    const auto s = impl_->file.open_dataset(name).shape();
    return {s.begin(), s.end()};
  } catch (const H5Error& e) {
    throw RolloutError(e.what());
  }
}

RolloutFile open_rollout(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw RolloutError(path + ": no such file");
  RolloutFile r;
  r.impl_->owner = &r;
  r.impl_->path = path;
  try {
    try {
      r.impl_->file = File(path, FileMode::read_only);
    } catch (const H5Error&) {
      // a writer still has it open, or was killed: SWMR read mode reads it as of its last flush
      r.impl_->file = File(path, FileMode::read_only_swmr);
      r.swmr_ = true;
    }
  } catch (const H5Error&) {
    throw RolloutError(path + ": not an HDF5 file (or unreadable)");
  }
  const File& f = r.impl_->file;
  try {
    if (!f.has_attribute("schema_version")) throw RolloutError(path + ": not a rollout file (no schema_version)");
    r.schema_version_ = f.int_attribute("schema_version");
    if (r.schema_version_ != kRolloutSchemaVersion)
      throw RolloutError(path + ": rollout schema version " + std::to_string(r.schema_version_) +
                         ", this build reads version " + std::to_string(kRolloutSchemaVersion));
    r.transitions_ = f.int_attribute("committed_transitions");
    r.episodes_ = f.int_attribute("committed_episodes");
    r.complete_ = f.int_attribute("complete") == 1;
  } catch (const H5Error& e) {
    throw RolloutError(e.what());
  }
  return r;
}

}  // namespace ir2l::io
