# aimpath_module(NAME SOURCES ... [DEPS ...] [PRIVATE_DEPS ...])
# One static library per pipeline stage: aimpath_<NAME>, alias aimpath::<NAME>.
# DEPS are public (their headers appear in ours); PRIVATE_DEPS are not.
# NAME must be in AIMPATH_STAGES (src/CMakeLists.txt), and a dependency aimpath::X must be
# a stage earlier in that list or aimpath::common (the stages' private helpers, linked for
# the build only: never installed, never seen by a consumer): anything else is a
# configure-time error naming both.
function(aimpath_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  list(JOIN AIMPATH_STAGES " " stages_text)
  list(FIND AIMPATH_STAGES ${name} own_index)
  if(own_index EQUAL -1)
    message(FATAL_ERROR "aimpath_module(${name}): '${name}' is not in AIMPATH_STAGES (${stages_text})")
  endif()
  set(private_deps)
  foreach(dep IN LISTS M_DEPS M_PRIVATE_DEPS)
    if(NOT dep MATCHES "^aimpath::(.+)$")
      continue()
    endif()
    set(stage ${CMAKE_MATCH_1})
    if(stage STREQUAL "common")
      if(dep IN_LIST M_DEPS)
        message(FATAL_ERROR "aimpath_module(${name}): aimpath::common is private: list it in PRIVATE_DEPS")
      endif()
      continue()
    endif()
    list(FIND AIMPATH_STAGES ${stage} dep_index)
    if(dep_index EQUAL -1)
      message(FATAL_ERROR "aimpath_module(${name}): links aimpath::${stage}, which is not a stage "
                          "(AIMPATH_STAGES: ${stages_text})")
    endif()
    if(NOT dep_index LESS own_index)
      message(FATAL_ERROR "aimpath_module(${name}): links aimpath::${stage}, but stage '${stage}' is not "
                          "before '${name}' in AIMPATH_STAGES (${stages_text}): a stage links only "
                          "the stages before it")
    endif()
  endforeach()
  foreach(dep IN LISTS M_PRIVATE_DEPS)
    if(dep STREQUAL "aimpath::common")
      list(APPEND private_deps "$<BUILD_INTERFACE:aimpath::common>")
    else()
      list(APPEND private_deps ${dep})
    endif()
  endforeach()
  set(target aimpath_${name})
  add_library(${target} STATIC ${M_SOURCES})
  add_library(aimpath::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_link_libraries(${target} PUBLIC ${M_DEPS} PRIVATE ${private_deps})
  install(TARGETS ${target} EXPORT aimpathTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

# aimpath_stage_graph(FILE): writes each stage's direct dependencies as CMake links them
# (the targets' LINK_LIBRARIES, public and private), one line per stage in AIMPATH_STAGES
# order: "<stage>: <stage deps, ','-separated> | <other deps, ','-separated>", with
# aimpath::X written X and a third-party Pkg::target written Pkg. Read by the test that
# compares docs/architecture.md's stage table with the build (tests/architecture/).
function(aimpath_stage_graph file)
  set(text "")
  foreach(stage IN LISTS AIMPATH_STAGES)
    get_target_property(libs aimpath_${stage} LINK_LIBRARIES)
    set(stages)
    set(others)
    foreach(lib IN LISTS libs)
      if(lib MATCHES "^\\$<BUILD_INTERFACE:(.*)>$")
        set(lib ${CMAKE_MATCH_1})
      endif()
      if(lib MATCHES "^aimpath::(.+)$")
        if(CMAKE_MATCH_1 IN_LIST AIMPATH_STAGES)
          list(APPEND stages ${CMAKE_MATCH_1})
        else()
          list(APPEND others ${CMAKE_MATCH_1})
        endif()
      elseif(lib MATCHES "^([^:]+)::")
        list(APPEND others ${CMAKE_MATCH_1})
      else()
        list(APPEND others ${lib})
      endif()
    endforeach()
    list(REMOVE_DUPLICATES stages)
    list(REMOVE_DUPLICATES others)
    list(JOIN stages "," stages)
    list(JOIN others "," others)
    string(APPEND text "${stage}: ${stages} | ${others}\n")
  endforeach()
  file(GENERATE OUTPUT ${file} CONTENT "${text}")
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
