// Output files that appear whole or not at all: written to a temporary name beside the target and
// renamed over it by commit(). A writer destroyed without commit() removes its temporary file, so
// an error or a crash never leaves a half-written file under the final name.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace ir2l {

struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class AtomicFile {
 public:
  // refuses an existing `path` unless `overwrite`; checks that the folder is writable
  AtomicFile(const std::string& path, bool overwrite) : path_(path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!overwrite && fs::exists(path, ec)) throw OutputError(path + ": exists (pass --overwrite to replace it)");
    tmp_ = path + ".tmp-" + std::to_string(::getpid());
    out_.open(tmp_, std::ios::binary | std::ios::trunc);
    if (!out_) throw OutputError(path + ": cannot write here");
  }
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile() {
    if (!committed_) {
      out_.close();
      std::remove(tmp_.c_str());
    }
  }

  std::ostream& stream() { return out_; }
  const std::string& temp_path() const { return tmp_; }

  void commit() {
    out_.flush();
    if (!out_) throw OutputError(path_ + ": write failed (disk full?)");
    out_.close();
    if (std::rename(tmp_.c_str(), path_.c_str()) != 0) throw OutputError(path_ + ": cannot rename into place");
    committed_ = true;
  }

 private:
  std::string path_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace ir2l
