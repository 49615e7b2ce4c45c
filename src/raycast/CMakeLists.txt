# raycast: BVH (binned SAH, 8-wide) and the watertight ray–triangle test (paper §4–5).
# The headers here are private to the stage (not installed); tests and benchmarks that
# look inside a tree add this directory to their include path.
aimpath_module(raycast
  SOURCES
    bvh.cpp
    bvh_builder.cpp
    bvh_collapse.cpp
    bvh_leaves.cpp
    bvh_refit.cpp
    bvh_nearest.cpp
    bvh_traverse.cpp
    bvh_traverse.inc
    bvh_build.hpp
    bvh_isa.hpp
    bvh_leaf.hpp
    bvh_node.hpp
    float_round.hpp
    box_ray.hpp
    watertight.hpp
    brute_force.cpp
    vertical_grid.cpp
  DEPS aimpath::core)
# The BVH and the brute-force reference must round identically (bit-equal hits): no
# contraction of a*b+c into an FMA in one place and not in another (the BVH's AVX2 leaf
# test repeats the scalar test's operations lane by lane and relies on this too).
target_compile_options(aimpath_raycast PRIVATE -ffp-contract=off)
