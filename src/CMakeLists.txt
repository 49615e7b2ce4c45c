# Pipeline stages in dependency order; a stage may link only the ones before it.
set(AIMPATH_STAGES core io cloud surface scene raycast path PARENT_SCOPE)
set(_stages core io cloud surface scene raycast path)
set(_aimpath_built "")
foreach(stage IN LISTS _stages)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
    list(APPEND _aimpath_built aimpath_${stage})
  endif()
endforeach()

# aimpath::aimpath — every stage, for applications and find_package(aimpath) users.
add_library(aimpath_all INTERFACE)
add_library(aimpath::aimpath ALIAS aimpath_all)
set_target_properties(aimpath_all PROPERTIES EXPORT_NAME aimpath)
target_link_libraries(aimpath_all INTERFACE ${_aimpath_built})
install(TARGETS aimpath_all EXPORT aimpathTargets)
