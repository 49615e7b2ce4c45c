# The map and the build agree: docs/architecture.md's stage table equals the stages' link
# graph as CMake built it (aimpath_stage_graph.txt, written at configure time from the
# targets' LINK_LIBRARIES), and aimpath_module refuses a dependency that points backwards.
add_test(NAME Architecture.StageTableIsTheLinkGraph
         COMMAND ${CMAKE_COMMAND} -DDOC=${PROJECT_SOURCE_DIR}/docs/architecture.md
                 -DGRAPH=${PROJECT_BINARY_DIR}/aimpath_stage_graph.txt
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/stage_table.cmake)
add_test(NAME Architecture.BackwardDependencyIsAConfigureError
         COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/backward_dependency
                 -B ${CMAKE_CURRENT_BINARY_DIR}/backward_dependency
                 -DAIMPATH_MODULE=${PROJECT_SOURCE_DIR}/cmake/aimpath_module.cmake)
set_tests_properties(Architecture.BackwardDependencyIsAConfigureError PROPERTIES
  PASS_REGULAR_EXPRESSION "aimpath_module\\(early\\): links aimpath::late, but stage 'late' is not[ \n]+before[ \n]+'early'")
