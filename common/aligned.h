// 64-byte aligned storage for SoA arrays and network buffers (one cache line, one AVX-512 vector).
#pragma once

#include <cstddef>
#include <new>
#include <vector>

namespace ir2l {

inline constexpr std::size_t kAlign = 64;

template <class T>
struct AlignedAllocator {
  using value_type = T;
  AlignedAllocator() = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new (n * sizeof(T), std::align_val_t{kAlign})); }
  void deallocate(T* p, std::size_t) { ::operator delete (p, std::align_val_t{kAlign}); }
  template <class U>
  bool operator==(const AlignedAllocator<U>&) const {
    return true;
  }
};

template <class T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

// rounds n up to a multiple of m
constexpr int round_up(int n, int m) { return (n + m - 1) / m * m; }

}  // namespace ir2l
