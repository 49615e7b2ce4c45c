aimpath_module(core
  SOURCES atomic_file.cpp
  DEPS Eigen3::Eigen)
