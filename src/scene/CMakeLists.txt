aimpath_module(scene
  SOURCES placeholder.cpp
  DEPS aimpath::core)
