# End-to-end tests of the `aimpath` command: they run the built binary.
aimpath_test(apps_tests
  SOURCES cli_test.cpp
  DEPS aimpath::scene aimpath::io aimpath::path nlohmann_json::nlohmann_json)
target_compile_definitions(apps_tests PRIVATE
  AIMPATH_CLI="$<TARGET_FILE:aimpath>"
  AIMPATH_VERSION="${PROJECT_VERSION}")
add_dependencies(apps_tests aimpath)

# `aimpath smooth`, `aimpath ik`, `aimpath reach` end to end.
aimpath_test(motion_cli_tests
  SOURCES motion_cli_test.cpp
  DEPS aimpath::path nlohmann_json::nlohmann_json)
target_compile_definitions(motion_cli_tests PRIVATE AIMPATH_CLI="$<TARGET_FILE:aimpath>")
add_dependencies(motion_cli_tests aimpath)

# `aimpath send` and `aimpath listen` end to end on loopback.
aimpath_test(link_cli_tests
  SOURCES link_cli_test.cpp
  DEPS aimpath::link aimpath::arm)
target_compile_definitions(link_cli_tests PRIVATE AIMPATH_CLI="$<TARGET_FILE:aimpath>")
add_dependencies(link_cli_tests aimpath)
