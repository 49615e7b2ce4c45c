# raycast: BVH (binned SAH) and the watertight ray–triangle test (paper §4–5).
aimpath_module(raycast
  SOURCES
    bvh.cpp
    brute_force.cpp
    vertical_grid.cpp
  DEPS aimpath::core Threads::Threads)
# The BVH and the brute-force reference must round identically (bit-equal hits): no
# contraction of a*b+c into an FMA in one place and not in another.
target_compile_options(aimpath_raycast PRIVATE -ffp-contract=off)
