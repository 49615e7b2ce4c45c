aimpath_test(link_tests
  SOURCES
    wire_test.cpp
    controller_test.cpp
    loopback_test.cpp
  DEPS aimpath::link Threads::Threads)
