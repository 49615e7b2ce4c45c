# One GoogleTest executable per stage, mirroring src/.
foreach(stage IN LISTS AIMPATH_STAGES ITEMS apps)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
