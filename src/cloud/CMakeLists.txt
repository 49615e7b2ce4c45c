aimpath_module(cloud
  SOURCES placeholder.cpp
  DEPS aimpath::io
  PRIVATE_DEPS nanoflann::nanoflann)
