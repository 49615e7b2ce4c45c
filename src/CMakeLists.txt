# Pipeline stages in dependency order; a stage may link only the ones before it.
set(AIMPATH_STAGES core io cloud surface scene raycast path motion arm collision link link_checks operation)
set(_aimpath_core_stages ${AIMPATH_STAGES})
# After every stage, each optional: the front ends' own libraries, the only targets that
# link their heavy dependencies (sim: MuJoCo; rehearsal: the simulator's scenario runner).
if(AIMPATH_BUILD_SIM)
  list(APPEND AIMPATH_STAGES sim rehearsal)
endif()
set(AIMPATH_STAGES ${AIMPATH_STAGES} PARENT_SCOPE)
add_subdirectory(common)  # private helpers of the stages, not a stage
foreach(stage IN LISTS AIMPATH_STAGES)
  add_subdirectory(${stage})
endforeach()

# aimpath::aimpath — every stage but the optional front-end libraries, for applications
# and find_package(aimpath) users (aimpath::sim is linked by name).
add_library(aimpath_all INTERFACE)
add_library(aimpath::aimpath ALIAS aimpath_all)
set_target_properties(aimpath_all PROPERTIES EXPORT_NAME aimpath)
list(TRANSFORM _aimpath_core_stages PREPEND aimpath_ OUTPUT_VARIABLE _aimpath_libraries)
target_link_libraries(aimpath_all INTERFACE ${_aimpath_libraries})
install(TARGETS aimpath_all EXPORT aimpathTargets)

# Each stage's direct dependencies, for tests/architecture (the stage table's check).
aimpath_stage_graph(${PROJECT_BINARY_DIR}/aimpath_stage_graph.txt)
