# Side by side with the peers: one program per implementation, so the heavy
# PCL/Open3D headers compile apart and a peer that is not installed skips only itself.
# Benchmark-only: nothing else needs these packages. Run by scripts/bench-peers.
function(aimpath_peer_bench name)
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_link_libraries(${name} PRIVATE ${ARGN})
endfunction()

aimpath_peer_bench(peers_aimpath aimpath::raycast aimpath::surface)
aimpath_peer_bench(peers_cgal aimpath::core CGAL::CGAL)

find_package(embree 3 QUIET)
if(embree_FOUND)
  aimpath_peer_bench(peers_embree aimpath::core embree)
else()
  message(STATUS "bench/peers: Embree 3 not found (scripts/install-deps --bench): peers_embree skipped")
endif()

# Debian's VTK (pulled in by PCLConfig) names MPI::MPI_C in its link interface, which a
# CXX-only project cannot find: stand in the system libmpi (nothing here calls MPI).
if(NOT TARGET MPI::MPI_C)
  find_library(AIMPATH_PEERS_LIBMPI mpi)
  if(AIMPATH_PEERS_LIBMPI)
    add_library(MPI::MPI_C UNKNOWN IMPORTED)
    set_target_properties(MPI::MPI_C PROPERTIES IMPORTED_LOCATION ${AIMPATH_PEERS_LIBMPI})
  endif()
endif()
find_package(PCL QUIET COMPONENTS common search features surface segmentation sample_consensus kdtree)
if(PCL_FOUND)
  aimpath_peer_bench(peers_pcl aimpath::core ${PCL_LIBRARIES})
  target_include_directories(peers_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(peers_pcl PRIVATE ${PCL_DEFINITIONS})
else()
  message(STATUS "bench/peers: PCL not found (scripts/install-deps --bench): peers_pcl skipped")
endif()

find_package(Open3D QUIET)
if(Open3D_FOUND)
  aimpath_peer_bench(peers_open3d aimpath::core Open3D::Open3D)
else()
  message(STATUS "bench/peers: Open3D not found (scripts/install-deps --bench): peers_open3d skipped")
endif()
