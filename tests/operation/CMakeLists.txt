aimpath_test(operation_tests
  SOURCES operation_test.cpp
  DEPS aimpath::operation aimpath::scene Threads::Threads)
