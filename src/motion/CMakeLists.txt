# motion: B-spline smoothing of the tool path and its timing (paper §6).
aimpath_module(motion
  SOURCES
    bspline.cpp
    smooth.cpp
    timing.cpp
    timed_io.cpp
  DEPS aimpath::path
  PRIVATE_DEPS aimpath::common)
