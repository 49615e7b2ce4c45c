# operation: one supervised manipulative operation, scan to execution, for every front end;
# the built-in scenario and its truth checks.
aimpath_module(operation
  SOURCES
    operation.cpp
    operation_plan.cpp
    operation_motion.cpp
    operation_collision.cpp
    collision_step.hpp
    operation_link.cpp
    state.hpp
    documents.cpp
    truth.cpp
    demo.cpp
  DEPS aimpath::io aimpath::link aimpath::arm aimpath::collision aimpath::scene
  PRIVATE_DEPS aimpath::common)
