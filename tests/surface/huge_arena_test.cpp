// The Delaunay mesher's arena (src/surface/huge_arena.hpp): blocks are aligned, disjoint
// and owned by the arena that made them; the allocator falls back to the heap with no
// arena, arenas nest, and a container grown inside an arena keeps its values.
#include "huge_arena.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <list>
#include <vector>

namespace aimpath::surface::detail {
namespace {

TEST(HugeArena, BlocksAreAlignedDisjointAndOwned) {
  const HugeArena arena;
  ASSERT_EQ(HugeArena::current(), &arena);
  std::vector<std::pair<std::byte*, std::size_t>> blocks;
  for (std::size_t k = 1; k <= 300; ++k) {
    const std::size_t bytes = 977 * k;  // up to ~290 KiB, as CGAL's growing blocks
    auto* p = static_cast<std::byte*>(const_cast<HugeArena&>(arena).allocate(bytes));
    ASSERT_EQ(reinterpret_cast<std::uintptr_t>(p) % alignof(std::max_align_t), 0u);
    std::memset(p, static_cast<int>(k), bytes);
    EXPECT_TRUE(arena.owns(p));
    EXPECT_TRUE(arena.owns(p + bytes - 1));
    blocks.emplace_back(p, bytes);
  }
  // A block bigger than a chunk gets a chunk of its own.
  auto* big = static_cast<std::byte*>(const_cast<HugeArena&>(arena).allocate(std::size_t{40} << 20));
  EXPECT_TRUE(arena.owns(big + (std::size_t{40} << 20) - 1));
  // Nothing overwrote anything: every block still holds its own byte.
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    const auto [p, bytes] = blocks[k];
    for (std::size_t i = 0; i < bytes; i += 97) ASSERT_EQ(p[i], static_cast<std::byte>(k + 1)) << k;
  }
  int on_stack = 0;
  EXPECT_FALSE(arena.owns(&on_stack));
}

TEST(HugeArena, ArenasNestAndTheAllocatorFallsBackToTheHeap) {
  EXPECT_EQ(HugeArena::current(), nullptr);
  ArenaAllocator<int> allocator;
  int* heap = allocator.allocate(10);  // no arena: the heap (freed below; ASan checks)
  {
    const HugeArena outer;
    {
      const HugeArena inner;
      EXPECT_EQ(HugeArena::current(), &inner);
      int* p = allocator.allocate(10);
      EXPECT_TRUE(inner.owns(p));
      EXPECT_FALSE(outer.owns(p));
      allocator.deallocate(p, 10);  // a no-op: freed with inner
    }
    EXPECT_EQ(HugeArena::current(), &outer);
    allocator.deallocate(heap, 10);  // not the arena's: back to the heap
  }
  EXPECT_EQ(HugeArena::current(), nullptr);
}

TEST(HugeArena, ContainersGrowInsideAnArena) {
  const HugeArena arena;
  std::vector<std::uint64_t, ArenaAllocator<std::uint64_t>> v;
  std::list<int, ArenaAllocator<int>> l;
  for (std::uint64_t i = 0; i < 200000; ++i) {
    v.push_back(i * i);
    if (i % 100 == 0) l.push_back(static_cast<int>(i));
  }
  for (std::uint64_t i = 0; i < v.size(); ++i) ASSERT_EQ(v[i], i * i);
  EXPECT_EQ(l.size(), 2000u);
  EXPECT_TRUE(arena.owns(v.data()));
}

}  // namespace
}  // namespace aimpath::surface::detail
