aimpath_module(raycast
  SOURCES placeholder.cpp
  DEPS aimpath::core Threads::Threads)
