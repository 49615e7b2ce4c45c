// A bump arena on transparent huge pages for the triangulation's blocks (private to the
// Delaunay mesher). CGAL's Compact_container allocates its vertices and faces in blocks
// that grow by 16 elements at a time — a few hundred KiB each, too small for malloc to
// place on huge pages — and a 1M-point triangulation's ~160 MB of them would otherwise be
// first touched 4 KiB at a time (~10 µs a page on a VM: a third of the meshing time).
// The arena hands out those blocks from 2 MiB-aligned chunks advised to use huge pages,
// and frees them all at once.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

#include "aimpath/core/huge_pages.hpp"

namespace aimpath::surface::detail {

class HugeArena {
 public:
  /// Makes this arena the current one of the calling thread until it is destroyed (arenas
  /// nest). Everything allocated through ArenaAllocator in that time must be freed before.
  HugeArena() : previous_(current_) { current_ = this; }
  ~HugeArena() {
    current_ = previous_;
    for (const Chunk& chunk : chunks_) std::free(chunk.begin);
  }
  HugeArena(const HugeArena&) = delete;
  HugeArena& operator=(const HugeArena&) = delete;

  static HugeArena* current() { return current_; }

  void* allocate(std::size_t bytes) {
    bytes = (bytes + kAlign - 1) / kAlign * kAlign;
    if (bytes > static_cast<std::size_t>(end_ - next_)) {
      const std::size_t size = std::max(kChunk, (bytes + kHuge - 1) / kHuge * kHuge);
      void* chunk = std::aligned_alloc(kHuge, size);
      if (chunk == nullptr) throw std::bad_alloc();
      chunks_.push_back({static_cast<std::byte*>(chunk), size});
      advise_huge_pages(chunk, size);
      next_ = static_cast<std::byte*>(chunk);
      end_ = next_ + size;
    }
    void* p = next_;
    next_ += bytes;
    return p;
  }

  bool owns(const void* p) const {
    const auto* b = static_cast<const std::byte*>(p);
    return std::any_of(chunks_.begin(), chunks_.end(),
                       [&](const Chunk& chunk) { return b >= chunk.begin && b < chunk.begin + chunk.size; });
  }

 private:
  static constexpr std::size_t kHuge = std::size_t{2} << 20;
  static constexpr std::size_t kChunk = std::size_t{32} << 20;
  static constexpr std::size_t kAlign = alignof(std::max_align_t);
  inline static thread_local HugeArena* current_ = nullptr;

  struct Chunk {
    std::byte* begin;
    std::size_t size;
  };
  HugeArena* previous_;
  std::vector<Chunk> chunks_;
  std::byte* next_ = nullptr;
  std::byte* end_ = nullptr;
};

/// std::allocator, except that while a HugeArena is current on the thread it allocates
/// from it, and its blocks are then freed with the arena (deallocate is a no-op for them).
template <class T>
struct ArenaAllocator {
  using value_type = T;
  ArenaAllocator() = default;
  template <class U>
  ArenaAllocator(const ArenaAllocator<U>&) {}

  T* allocate(std::size_t n) {
    if (HugeArena* arena = HugeArena::current()) return static_cast<T*>(arena->allocate(n * sizeof(T)));
    return std::allocator<T>{}.allocate(n);
  }
  void deallocate(T* p, std::size_t n) {
    const HugeArena* arena = HugeArena::current();
    if (arena != nullptr && arena->owns(p)) return;
    std::allocator<T>{}.deallocate(p, n);
  }
  template <class U>
  bool operator==(const ArenaAllocator<U>&) const { return true; }
};

}  // namespace aimpath::surface::detail
