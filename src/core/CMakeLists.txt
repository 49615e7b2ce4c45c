aimpath_module(core
  SOURCES atomic_file.cpp file_read.cpp huge_pages.cpp parallel_for.cpp quote.cpp text_numbers.cpp
  DEPS Eigen3::Eigen
  PRIVATE_DEPS Threads::Threads)
