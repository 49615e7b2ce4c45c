aimpath_module(core
  SOURCES atomic_file.cpp huge_pages.cpp parallel_for.cpp
  DEPS Eigen3::Eigen
  PRIVATE_DEPS Threads::Threads)
