// Huge-page advice is advice only: it keeps the memory's contents, accepts any range
// (unaligned, smaller than a huge page, empty), and reserve_huge reserves what it says.
#include "aimpath/core/huge_pages.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <numeric>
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

}  // namespace
}  // namespace aimpath
