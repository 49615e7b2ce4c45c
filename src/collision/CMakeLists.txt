# collision: the arm's links against the hull, the scanned surface and each other (FCL), every sample of
# a motion checked, and transits planned around them in joint space (OMPL RRT-Connect).
aimpath_module(collision
  SOURCES
    capsule_bvh.cpp
    checker.cpp
    motion_check.cpp
    self_collision.cpp
    transit.cpp
  DEPS aimpath::arm
  PRIVATE_DEPS aimpath::io fcl ompl::ompl)
