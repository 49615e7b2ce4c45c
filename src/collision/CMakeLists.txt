# collision: the arm's links against the hull and the scanned surface (FCL), every sample of
# a motion checked, and transits planned around them in joint space (OMPL RRT-Connect).
aimpath_module(collision
  SOURCES
    capsule_bvh.cpp
    checker.cpp
    motion_check.cpp
    transit.cpp
  DEPS aimpath::arm
  PRIVATE_DEPS aimpath::io fcl ompl::ompl)
