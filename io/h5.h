// A thin RAII wrapper over the HDF5 C API: files, groups, datasets (chunked, extendible along the
// first axis), attributes. The only place the project includes <hdf5.h>. HDF5's own error printing
// is silenced; every failed call throws H5Error with the file name and HDF5's innermost message.
// Serial HDF5 is not thread-safe: use one file from one thread at a time.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace ir2l::io {

struct H5Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// silences HDF5's automatic error printing (idempotent; called by every File constructor)
void silence_hdf5_errors();

// the HDF5 type of a C++ element type (memory and file types are the same little-endian types)
template <typename T>
hid_t h5_type();
template <>
inline hid_t h5_type<float>() {
  return H5T_NATIVE_FLOAT;
}
template <>
inline hid_t h5_type<double>() {
  return H5T_NATIVE_DOUBLE;
}
template <>
inline hid_t h5_type<int32_t>() {
  return H5T_NATIVE_INT32;
}
template <>
inline hid_t h5_type<int64_t>() {
  return H5T_NATIVE_INT64;
}
template <>
inline hid_t h5_type<uint8_t>() {
  return H5T_NATIVE_UINT8;
}
template <>
inline hid_t h5_type<uint32_t>() {
  return H5T_NATIVE_UINT32;
}
template <>
inline hid_t h5_type<uint64_t>() {
  return H5T_NATIVE_UINT64;
}

// an owned hid_t, closed by the matching H5?close on destruction; move-only
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      closer_ = o.closer_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  ~Handle() { reset(); }
  hid_t get() const { return id_; }
  // gives up ownership without closing
  hid_t release() {
    const hid_t id = id_;
    id_ = H5I_INVALID_HID;
    return id;
  }
  bool valid() const { return id_ >= 0; }
  void reset() {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = H5I_INVALID_HID;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// throws H5Error("<file>: <what> (<HDF5 message>)") when status < 0; clears the error stack
void check(herr_t status, const std::string& file, const std::string& what);
hid_t check_id(hid_t id, const std::string& file, const std::string& what);

// a boolean HDF5 type in h5py's convention (enum over int8: FALSE = 0, TRUE = 1): h5py and numpy
// read it as bool; written from and read into uint8_t 0/1
Handle bool_type(const std::string& file);

// files, groups and datasets carry attributes
class Object {
 public:
  hid_t id() const { return h_.get(); }
  const std::string& file_name() const { return file_; }

  bool has_attribute(const std::string& name) const;
  // creates or replaces (same type: rewritten in place, which SWMR write mode allows)
  void set_attribute(const std::string& name, int64_t value);
  void set_attribute(const std::string& name, double value);
  void set_attribute(const std::string& name, const std::string& value);  // variable-length UTF-8
  int64_t int_attribute(const std::string& name) const;
  double double_attribute(const std::string& name) const;
  std::string string_attribute(const std::string& name) const;

 protected:
  Object() = default;
  Object(Handle h, std::string file) : h_(std::move(h)), file_(std::move(file)) {}
  Handle h_;
  std::string file_;
};

struct DatasetOptions {
  hsize_t chunk_rows = 4096;
  int deflate = 0;  // 0: no filter; 1..9: shuffle + deflate at this level
  size_t chunk_cache_bytes = 16u << 20;
};

// a dataset of shape [rows, cols...], extendible along rows (maxshape [unlimited, cols...])
class Dataset : public Object {
 public:
  Dataset() = default;
  Dataset(Handle h, std::string file, std::string name);
  const std::string& name() const { return name_; }
  std::vector<hsize_t> shape() const;
  hsize_t rows() const { return shape()[0]; }
  // elements per row (product of the trailing dims)
  hsize_t row_elements() const;
  void set_rows(hsize_t rows);
  // writes `count` rows at `start` (the extent must already cover them); mem_type describes `data`
  void write_rows(hsize_t start, hsize_t count, const void* data, hid_t mem_type);
  // extends by `count` rows and writes them at the end
  void append_rows(hsize_t count, const void* data, hid_t mem_type);
  // reads rows [start, start + count)
  void read_rows(hsize_t start, hsize_t count, void* data, hid_t mem_type) const;
  template <typename T>
  std::vector<T> read(hsize_t max_rows = static_cast<hsize_t>(-1)) const {
    const hsize_t n = std::min(rows(), max_rows);
    std::vector<T> out(static_cast<size_t>(n * row_elements()));
    if (n > 0) read_rows(0, n, out.data(), h5_type<T>());
    return out;
  }
  H5T_class_t type_class() const;
  size_t type_size() const;

 private:
  std::string name_;
};

class Group : public Object {
 public:
  Group() = default;
  Group create_group(const std::string& name);
  Group open_group(const std::string& name) const;
  bool has_link(const std::string& name) const;
  // an empty, chunked dataset of shape [0, cols...] with file type `type`
  Dataset create_dataset(const std::string& name, hid_t type, const std::vector<hsize_t>& cols,
                         const DatasetOptions& options);
  Dataset open_dataset(const std::string& name) const;

 protected:
  using Object::Object;
  friend class File;
};

enum class FileMode {
  create_exclusive,  // new file; fails if it exists
  create_truncate,   // new file; replaces an existing one
  read_only,
  read_only_swmr,  // read a file that a SWMR writer has open (or that a killed writer left)
  read_write,
};

class File : public Group {
 public:
  File() = default;
  // creating files use the latest file format (needed for SWMR)
  File(const std::string& path, FileMode mode);
  File(File&&) noexcept = default;
  File& operator=(File&&) noexcept = default;
  ~File();
  void flush();
  // single-writer/multiple-reader mode: from here on the file stays readable whatever happens to
  // this process; no new objects (groups, datasets, attributes) may be created afterwards
  void start_swmr_write();
  void close();
  bool is_open() const { return h_.valid(); }
};

}  // namespace ir2l::io
