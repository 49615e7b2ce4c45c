aimpath_test(link_tests
  SOURCES
    wire_test.cpp
    controller_test.cpp
    loopback_test.cpp
    document_test.cpp
    stream_test.cpp
  DEPS aimpath::link aimpath::link_checks aimpath::arm aimpath::motion Threads::Threads)
