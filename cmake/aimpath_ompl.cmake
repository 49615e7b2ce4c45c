# ompl::ompl from the variables of OMPL 1.5's CMake config (Debian's libompl-dev has no
# imported target). Its OMPL_LIBRARIES also names Boost's serialization, filesystem and
# system libraries by their development symlinks, which Debian's libompl-dev does not pull
# in; libompl.so carries them as its own dependencies, so only the entries that exist are
# linked. Used by the build and by find_package(aimpath).
if(NOT TARGET ompl::ompl)
  set(_aimpath_ompl_libraries)
  foreach(_lib IN LISTS OMPL_LIBRARIES)
    if(NOT IS_ABSOLUTE "${_lib}" OR EXISTS "${_lib}")
      list(APPEND _aimpath_ompl_libraries "${_lib}")
    endif()
  endforeach()
  add_library(ompl::ompl INTERFACE IMPORTED)
  set_target_properties(ompl::ompl PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${OMPL_INCLUDE_DIRS}"
    INTERFACE_LINK_LIBRARIES "${_aimpath_ompl_libraries}")
endif()
