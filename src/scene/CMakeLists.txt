# scene: analytic seabed scenes (bottom, rough patch, pipe) and synthetic scans of them.
aimpath_module(scene
  SOURCES
    scene.cpp
    sampling.cpp
  DEPS aimpath::core)
