# path: targets from camera rays and tool trajectories on the surface (paper §3–5).
aimpath_module(path
  SOURCES
    trajectory.cpp
    surface_model.cpp
    targets.cpp
    flat.cpp
    transect.cpp
    quality.cpp
    template_curve.cpp
    trajectory_io.cpp
    targets_io.cpp
    trajectory_svg.cpp
    planner.cpp
  DEPS aimpath::raycast aimpath::surface
  PRIVATE_DEPS aimpath::common muparser::muparser)
# The pictures' height raster is a PNG written by stb_image_write (header only, compiled
# into trajectory_svg.cpp).
find_path(AIMPATH_STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)
target_include_directories(aimpath_path SYSTEM PRIVATE ${AIMPATH_STB_INCLUDE_DIR})
