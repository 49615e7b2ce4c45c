# One GoogleTest executable per stage, mirroring src/, and the command's end-to-end tests.
foreach(stage IN LISTS AIMPATH_STAGES ITEMS apps architecture fuzz)
  add_subdirectory(${stage})
endforeach()
if(AIMPATH_BUILD_GUI)
  add_subdirectory(gui)
endif()
# Every test executable above compiles with one shared precompiled header
# (cmake/aimpath_build_speed.cmake).
aimpath_test_precompiled_headers_under(${CMAKE_CURRENT_SOURCE_DIR})

# find_package(aimpath) from an installed tree, by a project outside this one whose
# CMakeLists.txt is the README's (tests/install/check-install.sh).
add_test(NAME Install.FindPackageConsumer
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/check-install.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR})
if(AIMPATH_SANITIZE)
  set_tests_properties(Install.FindPackageConsumer PROPERTIES
                       ENVIRONMENT "CONSUMER_CXX_FLAGS=-fsanitize=address,undefined")
endif()
