# End-to-end tests of the `aimpath` command: they run the built binary.
aimpath_test(apps_tests
  SOURCES cli_test.cpp
  DEPS aimpath::scene aimpath::io aimpath::path nlohmann_json::nlohmann_json)
target_compile_definitions(apps_tests PRIVATE
  AIMPATH_CLI="$<TARGET_FILE:aimpath>"
  AIMPATH_VERSION="${PROJECT_VERSION}")
add_dependencies(apps_tests aimpath)
