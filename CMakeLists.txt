cmake_minimum_required(VERSION 3.25)
project(aimpath VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Supervisory control of underwater manipulators: scans to tool paths")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(AIMPATH_BUILD_TESTS "Build the unit tests" ON)
option(AIMPATH_BUILD_BENCH "Build the benchmarks under bench/" ON)
option(AIMPATH_NATIVE "Compile with -march=native (benchmarks only; not for the vehicle)" OFF)
option(AIMPATH_BUILD_GUI "Build the operator console (GLFW, Dear ImGui, OpenGL 3.3 core)" ON)
option(AIMPATH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AIMPATH_BUILD_SIM "Build the simulator library aimpath::sim (MuJoCo 2.2.2, libmujoco-dev)" ON)

if(AIMPATH_NATIVE)
  add_compile_options(-march=native)
endif()
if(AIMPATH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Under ASan, Eigen stops trusting malloc's 16-byte alignment and allocates with its own
  # offset scheme; the system's libraries (OMPL, FCL) are not sanitized and free Eigen's
  # memory with plain free(). A template both instantiate (JacobiSVD<MatrixXd>::allocate: the
  # simulator's, interposing OMPL's in its random projections) then allocates one way and
  # frees the other. ASan's malloc is 16-byte aligned on x86-64 too: keep glibc's rule.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

include(GNUInstallDirs)
include(cmake/aimpath_module.cmake)
include(cmake/aimpath_build_speed.cmake)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CGAL 5.5 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(liblzf REQUIRED)
find_package(muparser REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(urdfdom REQUIRED)  # arm models (liburdfdom-dev)
# Collisions and transit planning (collision stage): Debian's libfcl-dev ships a CMake
# config with the imported target fcl; libompl-dev's config (share/ompl/cmake) sets only
# variables, so the target ompl::ompl is made from them (cmake/aimpath_ompl.cmake).
find_package(fcl 0.7 REQUIRED)
find_package(ompl 1.5 REQUIRED)
include(cmake/aimpath_ompl.cmake)
if(AIMPATH_BUILD_SIM)
  # Debian's libmujoco-dev ships a CMake config with the imported target mujoco::mujoco.
  find_package(mujoco 2.2 REQUIRED)
  # Debian 12's config also lists /usr/include/libqhull_r/ (of libqhull-dev), which no
  # MuJoCo header includes: keep only the include directories that exist.
  get_target_property(_mujoco_includes mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  set(_mujoco_existing)
  foreach(_dir IN LISTS _mujoco_includes)
    if(EXISTS "${_dir}")
      list(APPEND _mujoco_existing "${_dir}")
    endif()
  endforeach()
  set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mujoco_existing}")
endif()

# Real scans recorded by real sensors (PCL's test data, BSD): tests/data/real.
set(AIMPATH_REAL_DATA_DIR "${PROJECT_SOURCE_DIR}/tests/data/real" CACHE PATH "Real scans for reader tests")

# Library stages (src/), in dependency order (a stage links only stages before it):
#   core -> io -> cloud -> surface -> raycast -> path -> motion -> arm -> link;
#   scene (synthetic scans) -> core
add_subdirectory(src)
if(AIMPATH_BUILD_GUI)
  add_subdirectory(src/gui)  # after the stages: it drives the operation stage
endif()
add_subdirectory(apps)

if(AIMPATH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(AIMPATH_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# install + export: find_package(aimpath) gives aimpath::aimpath (every stage)
# and aimpath::<stage> for each stage alone. Beside them: the arm models in
# share/aimpath/arms and the format and protocol references in share/aimpath/doc.
include(CMakePackageConfigHelpers)
install(DIRECTORY include/aimpath DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY data/arms/ DESTINATION ${CMAKE_INSTALL_DATADIR}/aimpath/arms)
install(FILES docs/formats.md docs/protocol.md DESTINATION ${CMAKE_INSTALL_DATADIR}/aimpath/doc)
install(EXPORT aimpathTargets NAMESPACE aimpath:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/aimpath)
configure_package_config_file(cmake/aimpathConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/aimpathConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/aimpath)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/aimpathConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/aimpathConfig.cmake
              cmake/aimpath_ompl.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/aimpathConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/aimpath)
