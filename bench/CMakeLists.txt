# Benchmarks: separate executables, figures recorded in docs/performance.md.
foreach(stage IN LISTS AIMPATH_STAGES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
