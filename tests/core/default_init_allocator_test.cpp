// DefaultInitAllocator: a vector with it holds what is put in it at every size (small
// blocks from std::allocator, 2 MiB and more mapped, 2 MiB aligned), grows and copies like
// std::vector, leaves elements made without a value unwritten (a value written earlier into
// the same block is still there after a shrinking and growing resize), and counts its
// mapped blocks as whole huge pages.
#include "aimpath/core/default_init_allocator.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <numeric>
#include <string>

namespace aimpath {
namespace {

TEST(DefaultInitAllocator, HoldsValuesAtEverySize) {
  for (const std::size_t n : {std::size_t{1}, std::size_t{1000}, (std::size_t{2} << 20) / 8 - 1,
                              (std::size_t{2} << 20) / 8, std::size_t{3} << 20}) {
    DefaultInitVector<std::uint64_t> v(n);
    std::iota(v.begin(), v.end(), std::uint64_t{5});
    if (n * 8 >= kHugePageBytes) {
      EXPECT_EQ(reinterpret_cast<std::uintptr_t>(v.data()) % kHugePageBytes, 0u) << n;
    }
    DefaultInitVector<std::uint64_t> copy = v;
    v.push_back(1);  // grows: a new block, the elements moved
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(v[i], i + 5) << n;
      ASSERT_EQ(copy[i], i + 5) << n;
    }
    EXPECT_EQ(v.back(), 1u);
  }
}

TEST(DefaultInitAllocator, ResizeLeavesTrivialElementsUnwritten) {
  DefaultInitVector<double> v;
  v.reserve(100);
  v.resize(100);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<double>(i) + 0.5;
  v.resize(10);
  v.resize(100);  // within capacity: default-initialized, the old values stay
  for (std::size_t i = 0; i < v.size(); ++i) ASSERT_EQ(v[i], static_cast<double>(i) + 0.5) << i;
  v.resize(120, 7.0);  // a value given: written
  EXPECT_EQ(v[110], 7.0);
}

TEST(DefaultInitAllocator, ValueInitializedWhenAskedAndNonTrivialTypes) {
  DefaultInitVector<std::string> s(3);
  s.emplace_back("x");
  EXPECT_EQ(s[0], "");
  EXPECT_EQ(s[3], "x");
  DefaultInitVector<int> zeros(5, 0);
  for (int z : zeros) EXPECT_EQ(z, 0);
}

TEST(DefaultInitAllocator, AllocatedBytesCountsWholeHugePages) {
  DefaultInitVector<char> small(1000);
  EXPECT_EQ(allocated_bytes(small), small.capacity());
  DefaultInitVector<char> big(kHugePageBytes + 1);
  EXPECT_EQ(allocated_bytes(big), 2 * kHugePageBytes);
}

}  // namespace
}  // namespace aimpath
