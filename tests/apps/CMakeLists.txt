# End-to-end tests of the `aimpath` command: they run the built binary.
aimpath_test(apps_tests
  SOURCES cli_test.cpp
  DEPS aimpath::scene aimpath::io aimpath::path aimpath::link_checks nlohmann_json::nlohmann_json)
target_compile_definitions(apps_tests PRIVATE
  AIMPATH_CLI="$<TARGET_FILE:aimpath>"
  AIMPATH_VERSION="${PROJECT_VERSION}")
add_dependencies(apps_tests aimpath)

# Hostile input end to end: outputs, bounds, silent wrong answers, exit codes, quoting.
aimpath_test(hostile_cli_tests
  SOURCES hostile_cli_test.cpp
  DEPS nlohmann_json::nlohmann_json aimpath::core)
target_compile_definitions(hostile_cli_tests PRIVATE
  AIMPATH_CLI="$<TARGET_FILE:aimpath>"
  AIMPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(hostile_cli_tests aimpath)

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

# Every command's output byte for byte against tests/apps/golden/expected.txt (run.sh says
# how it was made and how to make it anew after a change that is meant).
add_test(NAME Apps.GoldenOutputs
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/golden/run.sh $<TARGET_FILE:aimpath> ${AIMPATH_REAL_DATA_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/golden-report.txt ${CMAKE_CURRENT_SOURCE_DIR}/golden/expected.txt)
set_tests_properties(Apps.GoldenOutputs PROPERTIES TIMEOUT 900)

# The README's command section, run as written in the folder the demo writes.
add_test(NAME Apps.ReadmeCommands
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/readme_commands.sh $<TARGET_FILE:aimpath> ${PROJECT_SOURCE_DIR}/README.md)
# Alone: its listener's 50 ms watchdog must not compete with another test for the CPU.
set_tests_properties(Apps.ReadmeCommands PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# `aimpath sim` end to end (a build with the simulator).
if(AIMPATH_BUILD_SIM)
  aimpath_test(sim_cli_tests
    SOURCES sim_cli_test.cpp
    DEPS nlohmann_json::nlohmann_json)
  target_compile_definitions(sim_cli_tests PRIVATE AIMPATH_CLI="$<TARGET_FILE:aimpath>")
  add_dependencies(sim_cli_tests aimpath)
endif()
