# operation: one supervised manipulative operation, scan to execution, for every front end;
# the built-in scenario and its truth checks.
aimpath_module(operation
  SOURCES
    operation.cpp
    documents.cpp
    truth.cpp
    demo.cpp
  DEPS aimpath::io aimpath::link aimpath::arm aimpath::scene
  PRIVATE_DEPS aimpath::common)
