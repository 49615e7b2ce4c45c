aimpath_module(core
  SOURCES atomic_file.cpp huge_pages.cpp
  DEPS Eigen3::Eigen)
