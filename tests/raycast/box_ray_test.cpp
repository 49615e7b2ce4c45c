// The BVH's float box ray (src/raycast/box_ray.hpp): the SSE2 set-up equals the plain C++
// reference bit for bit (every field, the padding lane too), over directions of every
// scale with zero and negative-zero components, origins near zero (float subnormals),
// far from it (georeferenced) and at the largest coordinate, and both t_min signs.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "box_ray.hpp"

namespace aimpath::raycast::detail {
namespace {

std::uint32_t bits(float f) { return std::bit_cast<std::uint32_t>(f); }

void expect_same_box_ray(const BoxRay& a, const BoxRay& b, int k) {
  for (int lane = 0; lane < 4; ++lane) {
    EXPECT_EQ(bits(a.org_near[lane]), bits(b.org_near[lane])) << k << " lane " << lane;
    EXPECT_EQ(bits(a.org_far[lane]), bits(b.org_far[lane])) << k << " lane " << lane;
    EXPECT_EQ(bits(a.inv_near[lane]), bits(b.inv_near[lane])) << k << " lane " << lane;
    EXPECT_EQ(bits(a.inv_far[lane]), bits(b.inv_far[lane])) << k << " lane " << lane;
  }
  EXPECT_EQ(bits(a.t_min), bits(b.t_min)) << k;
  EXPECT_EQ(a.signs, b.signs) << k;
}

TEST(BoxRay, FastSetUpEqualsTheReference) {
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> scale(-1074, 1023);
  std::uniform_int_distribution<int> origin_scale(-160, 99);
  int checked = 0;
  for (int k = 0; k < 40000; ++k) {
    Ray ray;
    switch (k % 4) {
      case 0: ray.origin = Vec3(unit(rng), unit(rng), unit(rng)) * 10.0; break;
      case 1:  // georeferenced (UTM-sized) coordinates
        ray.origin = Vec3(500000.0 + unit(rng), 6.0e6 + unit(rng), -20.0 + unit(rng));
        break;
      case 2:  // tiny: float subnormals, zeros of either sign after the rounding
        ray.origin = Vec3(unit(rng), unit(rng), unit(rng)) * std::ldexp(1.0, origin_scale(rng));
        break;
      default:  // every magnitude up to the largest origin a ray may have
        ray.origin = Vec3(unit(rng) * std::ldexp(1.0, origin_scale(rng)), std::copysign(1e30, unit(rng)),
                          k % 8 == 3 ? -0.0 : 0.0);
    }
    const int e = k < 200 ? -1074 + k : k < 400 ? 1023 - (k - 200) : scale(rng);
    ray.direction = Vec3(unit(rng), unit(rng), unit(rng)) * std::ldexp(1.0, e);
    if (k % 7 == 0) ray.direction[k % 3] = 0.0;
    if (k % 13 == 0) ray.direction[(k + 1) % 3] = -0.0;
    if (k % 17 == 0) ray.direction[(k + 2) % 3] *= 1e-300;  // below 2^-127 of the largest
    if (k % 5 == 0) ray.t_max = std::abs(unit(rng)) * 100.0;
    if (k % 3 == 0) ray.t_min = -std::abs(unit(rng));
    if (k % 9 == 0) ray.t_min = -std::numeric_limits<double>::infinity();
    PreparedRay r;
    if (!prepare_ray(ray, &r)) continue;
    ++checked;
    BoxRay fast, reference;
    std::memset(static_cast<void*>(&fast), 0xab, sizeof fast);  // no field left as it was
    std::memset(static_cast<void*>(&reference), 0xcd, sizeof reference);
    make_box_ray(r, &fast);
    make_box_ray_reference(r, &reference);
    expect_same_box_ray(fast, reference, k);
    if (HasFailure()) return;
  }
  EXPECT_GT(checked, 39000);
}

}  // namespace
}  // namespace aimpath::raycast::detail
