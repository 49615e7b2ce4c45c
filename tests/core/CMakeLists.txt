aimpath_test(core_tests
  SOURCES atomic_file_test.cpp quote_test.cpp huge_pages_test.cpp default_init_allocator_test.cpp parallel_for_test.cpp text_numbers_test.cpp
  DEPS aimpath::core)
