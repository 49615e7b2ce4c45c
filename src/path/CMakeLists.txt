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
