// Huge-page advice is advice only: it keeps the memory's contents, accepts any range
// (unaligned, smaller than a huge page, empty), and reserve_huge reserves what it says;
// map_huge gives 2 MiB-aligned, zeroed, writable blocks of every size asked, several at
// once apart from each other, and unmap_huge takes them back.
#include "aimpath/core/huge_pages.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

namespace aimpath {
namespace {

TEST(HugePages, AdviceKeepsContents) {
  std::vector<std::uint64_t> v(3 << 20);  // 24 MiB: several aligned huge pages inside
  std::iota(v.begin(), v.end(), std::uint64_t{7});
  advise_huge_pages(v.data(), v.size() * sizeof(v[0]));
  advise_huge_pages(v.data() + 1, 12345);  // unaligned, no whole huge page inside
  advise_huge_pages(v.data(), 0);
  advise_huge_pages(nullptr, 0);
  for (std::size_t i = 0; i < v.size(); ++i) ASSERT_EQ(v[i], i + 7) << i;
}

TEST(HugePages, ReserveHugeReservesAndKeepsElements) {
  std::vector<double> v = {1.0, 2.0, 3.0};
  reserve_huge(v, 1 << 20);
  EXPECT_GE(v.capacity(), std::size_t{1} << 20);
  EXPECT_EQ(v, (std::vector<double>{1.0, 2.0, 3.0}));
  std::vector<double> small;
  reserve_huge(small, 10);  // below the threshold: a plain reserve
  EXPECT_GE(small.capacity(), 10u);
  v.resize(1 << 20, 4.0);
  EXPECT_EQ(v[3], 4.0);
  EXPECT_EQ(v.back(), 4.0);
}

TEST(HugePages, MappedBlocksAreAlignedZeroedAndDisjoint) {
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  const std::size_t sizes[] = {1, 4096, kHuge - 1, kHuge, kHuge + 1, 5 * kHuge + 12345};
  std::vector<std::pair<unsigned char*, std::size_t>> blocks;
  for (const std::size_t bytes : sizes) {
    auto* p = static_cast<unsigned char*>(map_huge(bytes));
    ASSERT_NE(p, nullptr) << bytes;
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p) % kHuge, 0u) << bytes;
    for (std::size_t i = 0; i < bytes; i += 997) ASSERT_EQ(p[i], 0) << bytes << " at " << i;
    EXPECT_EQ(p[bytes - 1], 0) << bytes;
    blocks.emplace_back(p, bytes);
  }
  // Each block is filled with its own value: none overlaps another.
  for (std::size_t k = 0; k < blocks.size(); ++k)
    std::fill_n(blocks[k].first, blocks[k].second, static_cast<unsigned char>(k + 1));
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    const auto [p, bytes] = blocks[k];
    for (std::size_t i = 0; i < bytes; i += 991) ASSERT_EQ(p[i], k + 1) << bytes << " at " << i;
    EXPECT_EQ(p[bytes - 1], k + 1) << bytes;
  }
  for (const auto& [p, bytes] : blocks) unmap_huge(p, bytes);
  unmap_huge(nullptr, 0);  // like free(nullptr)
}

}  // namespace
}  // namespace aimpath
