# Seeded fuzz tests: every reader on mutated files (each case in a child process under a
# memory and a time bound, fuzz_one) and every command-line option with hostile values.
add_executable(fuzz_one fuzz_one.cpp)
target_compile_options(fuzz_one PRIVATE -Wall -Wextra)
target_link_libraries(fuzz_one PRIVATE aimpath::io aimpath::path aimpath::motion aimpath::arm aimpath::cloud
                                       aimpath::link_checks)

aimpath_test(fuzz_tests
  SOURCES fuzz_test.cpp cli_fuzz_test.cpp
  DEPS nlohmann_json::nlohmann_json aimpath::core)
target_include_directories(fuzz_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/apps)
target_compile_definitions(fuzz_tests PRIVATE
  AIMPATH_CLI="$<TARGET_FILE:aimpath>"
  AIMPATH_FUZZ_ONE="$<TARGET_FILE:fuzz_one>"
  AIMPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(fuzz_tests aimpath fuzz_one)
