# raycast: BVH (binned SAH, 8-wide) and the watertight ray–triangle test (paper §4–5).
aimpath_module(raycast
  SOURCES
    bvh.cpp
    bvh_traverse.inc
    float_round.hpp
    box_ray.hpp
    brute_force.cpp
    vertical_grid.cpp
  DEPS aimpath::core)
# The BVH and the brute-force reference must round identically (bit-equal hits): no
# contraction of a*b+c into an FMA in one place and not in another (the BVH's AVX2 leaf
# test repeats the scalar test's operations lane by lane and relies on this too).
target_compile_options(aimpath_raycast PRIVATE -ffp-contract=off)
