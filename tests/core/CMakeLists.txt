aimpath_test(core_tests SOURCES atomic_file_test.cpp huge_pages_test.cpp DEPS aimpath::core)
