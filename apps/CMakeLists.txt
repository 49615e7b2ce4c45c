if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/aimpath/CMakeLists.txt)
  add_subdirectory(aimpath)
endif()
