#include "io/h5.h"

#include <algorithm>
#include <mutex>

namespace ir2l::io {
namespace {

// the innermost (first pushed) description of the current error stack
herr_t innermost(unsigned n, const H5E_error2_t* err, void* data) {
  auto* out = static_cast<std::string*>(data);
  if (n == 0 && err->desc) *out = err->desc;
  return 0;
}

std::string error_stack_message() {
  std::string msg;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost, &msg);
  H5Eclear2(H5E_DEFAULT);
  return msg;
}

Handle make_space(const std::vector<hsize_t>& dims, const std::vector<hsize_t>& max, const std::string& file) {
  return Handle(check_id(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max.data()), file,
                         "cannot create a dataspace"),
                H5Sclose);
}

Handle scalar_space(const std::string& file) {
  return Handle(check_id(H5Screate(H5S_SCALAR), file, "cannot create a dataspace"), H5Sclose);
}

Handle string_type(const std::string& file) {
  Handle t(check_id(H5Tcopy(H5T_C_S1), file, "cannot create a string type"), H5Tclose);
  check(H5Tset_size(t.get(), H5T_VARIABLE), file, "cannot create a string type");
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), file, "cannot create a string type");
  return t;
}

}  // namespace

void silence_hdf5_errors() {
  static std::once_flag once;
  std::call_once(once, [] { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); });
}

void check(herr_t status, const std::string& file, const std::string& what) {
  if (status >= 0) return;
  const std::string detail = error_stack_message();
  throw H5Error(file + ": " + what + (detail.empty() ? "" : " (" + detail + ")"));
}

hid_t check_id(hid_t id, const std::string& file, const std::string& what) {
  check(id < 0 ? -1 : 0, file, what);
  return id;
}

Handle bool_type(const std::string& file) {
  Handle t(check_id(H5Tenum_create(H5T_NATIVE_INT8), file, "cannot create the bool type"), H5Tclose);
  const int8_t f = 0, tr = 1;
  check(H5Tenum_insert(t.get(), "FALSE", &f), file, "cannot create the bool type");
  check(H5Tenum_insert(t.get(), "TRUE", &tr), file, "cannot create the bool type");
  return t;
}

// ---- attributes ------------------------------------------------------------------------------------

bool Object::has_attribute(const std::string& name) const {
  const htri_t r = H5Aexists(id(), name.c_str());
  check(r < 0 ? -1 : 0, file_, "cannot query attribute '" + name + "'");
  return r > 0;
}

namespace {
void write_attribute(const Object& o, const std::string& name, hid_t file_type, hid_t mem_type, const void* value) {
  const std::string& file = o.file_name();
  if (H5Aexists(o.id(), name.c_str()) > 0) {
    Handle a(check_id(H5Aopen(o.id(), name.c_str(), H5P_DEFAULT), file, "cannot open attribute '" + name + "'"),
             H5Aclose);
    check(H5Awrite(a.get(), mem_type, value), file, "cannot write attribute '" + name + "'");
    return;
  }
  H5Eclear2(H5E_DEFAULT);
  Handle space = scalar_space(file);
  Handle a(check_id(H5Acreate2(o.id(), name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), file,
                    "cannot create attribute '" + name + "'"),
           H5Aclose);
  check(H5Awrite(a.get(), mem_type, value), file, "cannot write attribute '" + name + "'");
}

Handle open_attribute(const Object& o, const std::string& name) {
  return Handle(check_id(H5Aopen(o.id(), name.c_str(), H5P_DEFAULT), o.file_name(), "missing attribute '" + name + "'"),
                H5Aclose);
}
}  // namespace

void Object::set_attribute(const std::string& name, int64_t value) {
  write_attribute(*this, name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value);
}
void Object::set_attribute(const std::string& name, double value) {
  write_attribute(*this, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}
void Object::set_attribute(const std::string& name, const std::string& value) {
  Handle t = string_type(file_);
  const char* p = value.c_str();
  write_attribute(*this, name, t.get(), t.get(), &p);
}

int64_t Object::int_attribute(const std::string& name) const {
  Handle a = open_attribute(*this, name);
  int64_t v = 0;
  check(H5Aread(a.get(), H5T_NATIVE_INT64, &v), file_, "attribute '" + name + "' is not an integer");
  return v;
}
double Object::double_attribute(const std::string& name) const {
  Handle a = open_attribute(*this, name);
  double v = 0;
  check(H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v), file_, "attribute '" + name + "' is not a number");
  return v;
}
std::string Object::string_attribute(const std::string& name) const {
  Handle a = open_attribute(*this, name);
  Handle ftype(check_id(H5Aget_type(a.get()), file_, "cannot read attribute '" + name + "'"), H5Tclose);
  if (H5Tget_class(ftype.get()) != H5T_STRING) throw H5Error(file_ + ": attribute '" + name + "' is not a string");
  if (H5Tis_variable_str(ftype.get()) > 0) {
    Handle t = string_type(file_);
    char* p = nullptr;
    check(H5Aread(a.get(), t.get(), &p), file_, "cannot read attribute '" + name + "'");
    std::string s = p ? p : "";
    Handle space = scalar_space(file_);
    H5Dvlen_reclaim(t.get(), space.get(), H5P_DEFAULT, &p);
    return s;
  }
  const size_t n = H5Tget_size(ftype.get());
  std::string s(n, '\0');
  check(H5Aread(a.get(), ftype.get(), s.data()), file_, "cannot read attribute '" + name + "'");
  s.resize(std::min(s.size(), s.find('\0')));
  return s;
}

// ---- datasets --------------------------------------------------------------------------------------

Dataset::Dataset(Handle h, std::string file, std::string name)
    : Object(std::move(h), std::move(file)), name_(std::move(name)) {}

std::vector<hsize_t> Dataset::shape() const {
  Handle space(check_id(H5Dget_space(id()), file_, name_ + ": cannot get the dataspace"), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  check(rank, file_, name_ + ": cannot get the rank");
  std::vector<hsize_t> dims(static_cast<size_t>(rank));
  check(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), file_, name_ + ": cannot get the shape");
  return dims;
}

hsize_t Dataset::row_elements() const {
  const auto s = shape();
  hsize_t n = 1;
  for (size_t i = 1; i < s.size(); ++i) n *= s[i];
  return n;
}

void Dataset::set_rows(hsize_t rows) {
  auto s = shape();
  s[0] = rows;
  check(H5Dset_extent(id(), s.data()), file_, name_ + ": cannot extend the dataset (disk full?)");
}

namespace {
void rows_io(const Dataset& d, hsize_t start, hsize_t count, void* data, hid_t mem_type, bool write) {
  if (count == 0) return;
  const std::string& file = d.file_name();
  const std::string what = d.name() + (write ? ": cannot write rows (disk full?)" : ": cannot read rows");
  auto shape = d.shape();
  Handle fspace(check_id(H5Dget_space(d.id()), file, what), H5Sclose);
  std::vector<hsize_t> offset(shape.size(), 0), counts = shape;
  offset[0] = start;
  counts[0] = count;
  check(H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, offset.data(), nullptr, counts.data(), nullptr), file, what);
  Handle mspace = make_space(counts, counts, file);
  if (write)
    check(H5Dwrite(d.id(), mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, data), file, what);
  else
    check(H5Dread(d.id(), mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, data), file, what);
}
}  // namespace

void Dataset::write_rows(hsize_t start, hsize_t count, const void* data, hid_t mem_type) {
  rows_io(*this, start, count, const_cast<void*>(data), mem_type, true);
}

void Dataset::append_rows(hsize_t count, const void* data, hid_t mem_type) {
  if (count == 0) return;
  const hsize_t start = rows();
  set_rows(start + count);
  write_rows(start, count, data, mem_type);
}

void Dataset::read_rows(hsize_t start, hsize_t count, void* data, hid_t mem_type) const {
  rows_io(*this, start, count, data, mem_type, false);
}

H5T_class_t Dataset::type_class() const {
  Handle t(check_id(H5Dget_type(id()), file_, name_ + ": cannot get the type"), H5Tclose);
  return H5Tget_class(t.get());
}

size_t Dataset::type_size() const {
  Handle t(check_id(H5Dget_type(id()), file_, name_ + ": cannot get the type"), H5Tclose);
  return H5Tget_size(t.get());
}

// ---- groups ----------------------------------------------------------------------------------------

Group Group::create_group(const std::string& name) {
  return Group(Handle(check_id(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), file_,
                               "cannot create group '" + name + "'"),
                      H5Gclose),
               file_);
}

Group Group::open_group(const std::string& name) const {
  return Group(
      Handle(check_id(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), file_, "missing group '" + name + "'"), H5Gclose),
      file_);
}

bool Group::has_link(const std::string& name) const {
  const htri_t r = H5Lexists(id(), name.c_str(), H5P_DEFAULT);
  if (r < 0) H5Eclear2(H5E_DEFAULT);
  return r > 0;
}

Dataset Group::create_dataset(const std::string& name, hid_t type, const std::vector<hsize_t>& cols,
                              const DatasetOptions& options) {
  std::vector<hsize_t> dims{0}, max{H5S_UNLIMITED}, chunk{std::max<hsize_t>(1, options.chunk_rows)};
  for (hsize_t c : cols) {
    dims.push_back(c);
    max.push_back(c);
    chunk.push_back(c);
  }
  Handle space = make_space(dims, max, file_);
  const std::string what = "cannot create dataset '" + name + "'";
  Handle dcpl(check_id(H5Pcreate(H5P_DATASET_CREATE), file_, what), H5Pclose);
  check(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()), file_, what);
  if (options.deflate > 0) {
    check(H5Pset_shuffle(dcpl.get()), file_, what);
    check(H5Pset_deflate(dcpl.get(), static_cast<unsigned>(options.deflate)), file_, what);
  }
  Handle dapl(check_id(H5Pcreate(H5P_DATASET_ACCESS), file_, what), H5Pclose);
  check(H5Pset_chunk_cache(dapl.get(), 1021, options.chunk_cache_bytes, 0.75), file_, what);
  Handle d(
      check_id(H5Dcreate2(id(), name.c_str(), type, space.get(), H5P_DEFAULT, dcpl.get(), dapl.get()), file_, what),
      H5Dclose);
  return Dataset(std::move(d), file_, name);
}

Dataset Group::open_dataset(const std::string& name) const {
  return Dataset(
      Handle(check_id(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), file_, "missing dataset '" + name + "'"), H5Dclose),
      file_, name);
}

// ---- files -----------------------------------------------------------------------------------------

File::File(const std::string& path, FileMode mode) {
  silence_hdf5_errors();
  file_ = path;
  hid_t id = H5I_INVALID_HID;
  if (mode == FileMode::create_exclusive || mode == FileMode::create_truncate) {
    Handle fapl(check_id(H5Pcreate(H5P_FILE_ACCESS), path, "cannot create the file"), H5Pclose);
    check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST), path, "cannot create the file");
    id = H5Fcreate(path.c_str(), mode == FileMode::create_exclusive ? H5F_ACC_EXCL : H5F_ACC_TRUNC, H5P_DEFAULT,
                   fapl.get());
    check_id(id, path, "cannot create the file");
  } else {
    unsigned flags = H5F_ACC_RDONLY;
    if (mode == FileMode::read_only_swmr) flags |= H5F_ACC_SWMR_READ;
    if (mode == FileMode::read_write) flags = H5F_ACC_RDWR;
    id = check_id(H5Fopen(path.c_str(), flags, H5P_DEFAULT), path, "cannot open the file");
  }
  h_ = Handle(id, H5Fclose);
}

File::~File() = default;

void File::flush() { check(H5Fflush(id(), H5F_SCOPE_GLOBAL), file_, "cannot flush (disk full?)"); }

void File::start_swmr_write() { check(H5Fstart_swmr_write(id()), file_, "cannot start SWMR write mode"); }

void File::close() {
  if (!h_.valid()) return;
  const herr_t status = H5Fclose(h_.release());  // the id is gone either way
  check(status, file_, "cannot close the file (disk full?)");
}

}  // namespace ir2l::io
