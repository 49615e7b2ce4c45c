# aimpath_module(NAME SOURCES ... [DEPS ...] [PRIVATE_DEPS ...])
# One static library per pipeline stage: aimpath_<NAME>, alias aimpath::<NAME>.
# DEPS are public (their headers appear in ours); PRIVATE_DEPS are not.
function(aimpath_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  set(target aimpath_${name})
  add_library(${target} STATIC ${M_SOURCES})
  add_library(aimpath::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_link_libraries(${target} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  install(TARGETS ${target} EXPORT aimpathTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

# aimpath_test(NAME SOURCES ... DEPS ...): one GoogleTest executable per stage.
function(aimpath_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_compile_definitions(${name} PRIVATE
    AIMPATH_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data"
    AIMPATH_REAL_DATA="${AIMPATH_REAL_DATA_DIR}")
  target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()
