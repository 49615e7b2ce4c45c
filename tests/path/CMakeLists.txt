aimpath_test(path_tests
  SOURCES
    surface_model_test.cpp
    trajectory_test.cpp
    targets_test.cpp
    flat_test.cpp
    transect_test.cpp
    quality_test.cpp
    template_curve_test.cpp
    trajectory_io_test.cpp
    trajectory_svg_test.cpp
    planner_test.cpp
    noisy_surface_test.cpp
    random_scan_test.cpp
  DEPS aimpath::path aimpath::scene aimpath::io)
# The picture tests decode the height raster's PNG (stb_image, header only).
find_path(AIMPATH_STB_TEST_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)
target_include_directories(path_tests SYSTEM PRIVATE ${AIMPATH_STB_TEST_INCLUDE_DIR})
