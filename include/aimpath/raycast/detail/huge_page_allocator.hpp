// An allocator for the BVH's large arrays (private to the raycast stage; in a header
// only because Bvh's members use it).
#pragma once

#include <cstddef>
#include <cstdlib>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#include "aimpath/core/huge_pages.hpp"

namespace aimpath::raycast::detail {

/// std::allocator, except that blocks of 2 MiB and more are mapped from the kernel
/// directly, 2 MiB aligned and, on Linux, advised to use transparent huge pages
/// (core/huge_pages.hpp map_huge: building over a million triangles otherwise spends a
/// quarter of its time in page faults, and a build's cost does not depend on the malloc
/// arena's state), and that elements made without a value are default-initialized (a
/// trivial type is left unwritten, as by new T[n]).
template <class T>
struct HugePageAllocator {
  using value_type = T;
  static constexpr std::size_t kHuge = aimpath::kHugePageBytes;

  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) {}

  T* allocate(std::size_t n) {
    if (n > std::size_t(-1) / sizeof(T)) throw std::bad_alloc();
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kHuge) return std::allocator<T>{}.allocate(n);
    void* p = aimpath::map_huge(bytes);
    if (p == nullptr) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) {
    if (n * sizeof(T) < kHuge) return std::allocator<T>{}.deallocate(p, n);
    aimpath::unmap_huge(p, n * sizeof(T));
  }
  // resize() and emplace_back() without arguments default-initialize: a trivial T stays
  // unwritten (the BVH writes every element before reading it), so a large array is not
  // zeroed once more after the kernel zeroed its fresh pages.
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <class U>
  bool operator==(const HugePageAllocator<U>&) const { return true; }
};

template <class T>
using HugeVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace aimpath::raycast::detail
