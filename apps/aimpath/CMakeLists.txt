# The `aimpath` command: main.cpp + one file per command (a new command: its cmd_<name>.cpp
# here and one X(name) line in main.cpp).
add_executable(aimpath
  main.cpp
  cli_common.cpp
  mesher_args.cpp
  cmd_plane.cpp
  cmd_plan.cpp
  cmd_mesh.cpp
  cmd_demo.cpp
  cmd_smooth.cpp
  cmd_ik.cpp
  cmd_reach.cpp
  cmd_send.cpp
  cmd_listen.cpp)
target_compile_options(aimpath PRIVATE -Wall -Wextra)
# One translation unit for the whole command (CMake's unity build): CLI11 2.1's header
# costs about 7 CPU s at -O3 in every file that includes it (its validators are objects
# built in each file), once here. Names local to a file stay distinct across the files.
set_target_properties(aimpath PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
target_compile_definitions(aimpath PRIVATE AIMPATH_VERSION="${PROJECT_VERSION}")
target_link_libraries(aimpath PRIVATE aimpath::aimpath CLI11::CLI11 nlohmann_json::nlohmann_json)
if(AIMPATH_BUILD_SIM)
  target_sources(aimpath PRIVATE cmd_sim.cpp)
  target_compile_definitions(aimpath PRIVATE AIMPATH_HAS_SIM)
  target_link_libraries(aimpath PRIVATE aimpath::rehearsal)
endif()
if(AIMPATH_BUILD_GUI)
  target_sources(aimpath PRIVATE cmd_console.cpp)
  target_compile_definitions(aimpath PRIVATE AIMPATH_HAS_CONSOLE)
  target_link_libraries(aimpath PRIVATE aimpath::gui)
endif()
install(TARGETS aimpath RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
