# What makes a cold build (CI's, a fresh build folder) cheaper without changing what is
# built or tested: a faster linker, and one precompiled header for every test executable.
# Figures: docs/performance.md, "CI".

# Link with lld where the compiler can (lld, scripts/install-deps): it links the large
# test executables of the sanitizers' build in about a third of GNU ld's CPU time.
include(CheckLinkerFlag)
check_linker_flag(CXX "-fuse-ld=lld" AIMPATH_HAVE_LLD)
option(AIMPATH_USE_LLD "Link with lld (-fuse-ld=lld) where it is installed" ON)
if(AIMPATH_USE_LLD AND AIMPATH_HAVE_LLD)
  add_link_options(-fuse-ld=lld)
endif()

# The headers every test translation unit parses (GoogleTest, Eigen, nlohmann/json, the
# standard library), precompiled once in aimpath_test_pch and used by every test
# executable (aimpath_test_precompiled_headers): parsing them was about a third of a test
# file's compile time. Off by default under ccache, which does not cache a compile that
# uses a precompiled header without extra settings (sloppiness pch_defines,time_macros),
# and caches the headers' cost away anyway.
set(_aimpath_pch_default ON)
if(CMAKE_CXX_COMPILER_LAUNCHER MATCHES "ccache")
  set(_aimpath_pch_default OFF)
endif()
option(AIMPATH_TEST_PCH "One precompiled header for all test executables" ${_aimpath_pch_default})

function(aimpath_test_pch_target)
  if(NOT AIMPATH_TEST_PCH OR TARGET aimpath_test_pch)
    return()
  endif()
  set(source "${PROJECT_BINARY_DIR}/aimpath_test_pch.cpp")
  file(CONFIGURE OUTPUT "${source}" CONTENT "// The test executables' precompiled header is built with this target.\n")
  add_library(aimpath_test_pch OBJECT "${source}")
  # The same flags as a test executable's, so that its compiles can use the header.
  target_compile_options(aimpath_test_pch PRIVATE -Wall -Wextra)
  target_link_libraries(aimpath_test_pch PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json GTest::gtest)
  target_precompile_headers(aimpath_test_pch PRIVATE
    <gtest/gtest.h> <Eigen/Core> <Eigen/Geometry> <nlohmann/json.hpp>
    <algorithm> <array> <atomic> <chrono> <cmath> <cstdint> <cstdio> <cstring> <filesystem>
    <fstream> <functional> <limits> <map> <memory> <numeric> <optional> <random> <set>
    <sstream> <string> <thread> <utility> <vector>)
endfunction()

# aimpath_test_precompiled_headers(TARGET): TARGET (a test executable) compiles with the
# shared precompiled header; its include path gets what the header includes.
function(aimpath_test_precompiled_headers target)
  if(NOT AIMPATH_TEST_PCH)
    return()
  endif()
  aimpath_test_pch_target()
  target_link_libraries(${target} PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
  target_precompile_headers(${target} REUSE_FROM aimpath_test_pch)
endfunction()

# aimpath_test_precompiled_headers_under(DIR): the above for every executable defined in
# DIR or below it that links GoogleTest (aimpath_test's and those made by hand alike).
function(aimpath_test_precompiled_headers_under dir)
  get_property(targets DIRECTORY "${dir}" PROPERTY BUILDSYSTEM_TARGETS)
  foreach(target IN LISTS targets)
    get_target_property(type ${target} TYPE)
    get_target_property(libs ${target} LINK_LIBRARIES)
    if(type STREQUAL "EXECUTABLE" AND "GTest::gtest" IN_LIST libs)
      aimpath_test_precompiled_headers(${target})
    endif()
  endforeach()
  get_property(subdirs DIRECTORY "${dir}" PROPERTY SUBDIRECTORIES)
  foreach(subdir IN LISTS subdirs)
    aimpath_test_precompiled_headers_under("${subdir}")
  endforeach()
endfunction()
