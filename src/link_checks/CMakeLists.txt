# link_checks: the receiving side's checks of an uploaded trajectory against the
# controller's own arm (the arm stage's validation and forward kinematics, run again).
aimpath_module(link_checks
  SOURCES
    trajectory.cpp
  DEPS aimpath::link aimpath::arm
  PRIVATE_DEPS aimpath::common)
