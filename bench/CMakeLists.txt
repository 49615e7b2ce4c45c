# Benchmarks: separate executables (Google Benchmark), run by scripts/run-bench; figures
# recorded in docs/performance.md.
foreach(stage IN ITEMS io cloud surface raycast motion arm collision link operation)
  add_subdirectory(${stage})
endforeach()
if(AIMPATH_BUILD_SIM)
  add_subdirectory(sim)
endif()
if(AIMPATH_BUILD_GUI)
  add_subdirectory(gui)
endif()
# Side by side with Embree, Open3D, CGAL, PCL; each peer only where it is installed.
add_subdirectory(peers)
