// The allocator of large arrays that are sized first and written once afterwards (a BVH's
// nodes and leaves, the normals' per-thread scratch).
#pragma once

#include <cstddef>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#include "aimpath/core/huge_pages.hpp"

namespace aimpath {

/// std::allocator, except that
///  - an element made without a value is default-initialized: resize() and emplace_back()
///    leave a trivial T unwritten (as new T[n] does), so a large array is not zeroed once
///    more after the kernel zeroed its fresh pages, and scratch sized for every candidate
///    is not written before the few kept are;
///  - a block of kHugePageBytes (2 MiB) or more is mapped from the kernel directly, 2 MiB
///    aligned and advised to use transparent huge pages (map_huge in huge_pages.hpp), so
///    its cost does not depend on the malloc arena's state. Smaller blocks are
///    std::allocator's.
template <class T>
struct DefaultInitAllocator {
  using value_type = T;
  static constexpr std::size_t kHuge = kHugePageBytes;

  DefaultInitAllocator() = default;
  template <class U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}  // NOLINT: as std::allocator's

  T* allocate(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_alloc();
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kHuge) return std::allocator<T>{}.allocate(n);
    void* p = map_huge(bytes);
    if (p == nullptr) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) {
    if (n * sizeof(T) < kHuge) return std::allocator<T>{}.deallocate(p, n);
    unmap_huge(p, n * sizeof(T));
  }
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;  // default-initialized: no value written
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <class U>
  bool operator==(const DefaultInitAllocator<U>&) const { return true; }
};

/// A std::vector with DefaultInitAllocator.
template <class T>
using DefaultInitVector = std::vector<T, DefaultInitAllocator<T>>;

/// Bytes a DefaultInitVector holds from the heap: a mapped block is whole 2 MiB pages.
template <class T>
std::size_t allocated_bytes(const DefaultInitVector<T>& v) {
  constexpr std::size_t kHuge = DefaultInitAllocator<T>::kHuge;
  const std::size_t bytes = v.capacity() * sizeof(T);
  return bytes < kHuge ? bytes : (bytes + kHuge - 1) / kHuge * kHuge;
}

}  // namespace aimpath
