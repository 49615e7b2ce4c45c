# Benchmarks: separate executables (Google Benchmark), run by scripts/run-bench; figures
# recorded in docs/performance.md.
foreach(stage IN ITEMS io cloud surface raycast motion link)
  add_subdirectory(${stage})
endforeach()
