# common: the stages' private helpers (the JSON reader with its rules and messages),
# header-only. A stage links it with PRIVATE_DEPS aimpath::common, for the build only:
# it is neither installed nor exported, and no public header includes it.
add_library(aimpath_common INTERFACE)
add_library(aimpath::common ALIAS aimpath_common)
target_include_directories(aimpath_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aimpath_common INTERFACE aimpath::core nlohmann_json::nlohmann_json)
