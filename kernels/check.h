// Argument checks shared by every kernel: a bad argument throws std::invalid_argument whose message
// names the function and the argument. Checked in every build (they cost O(1) per call).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace ir2l::kernels {

[[noreturn]] inline void fail_arg(const char* fn, const std::string& what) {
  throw std::invalid_argument(std::string(fn) + ": " + what);
}

inline void require(bool ok, const char* fn, const std::string& what) {
  if (!ok) fail_arg(fn, what);
}

inline void require_ptr(const void* p, const char* fn, const char* name) {
  if (p == nullptr) fail_arg(fn, std::string(name) + " is null");
}

inline void require_positive(std::int64_t v, const char* fn, const char* name) {
  if (v <= 0) fail_arg(fn, std::string(name) + " must be > 0 (got " + std::to_string(v) + ")");
}

// a row-major matrix argument: non-null, rows > 0, cols > 0, leading dimension >= cols
inline void require_matrix(const void* p, std::int64_t rows, std::int64_t cols, std::int64_t ld, const char* fn,
                           const char* name) {
  require_ptr(p, fn, name);
  if (rows <= 0 || cols <= 0)
    fail_arg(fn, std::string(name) + " has a zero or negative size (" + std::to_string(rows) + "x" +
                     std::to_string(cols) + ")");
  if (ld < cols)
    fail_arg(fn, std::string(name) + " leading dimension " + std::to_string(ld) + " < columns " + std::to_string(cols));
}

}  // namespace ir2l::kernels
