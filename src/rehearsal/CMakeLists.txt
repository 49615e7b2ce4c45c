# rehearsal: a whole supervised operation run against the simulated vehicle, arm and work
# site (`aimpath sim`, docs/simulator.md): scenarios, the site, the sensors, the run over a
# loopback link to a link::Controller, its metrics, log, plots and pictures.
find_path(AIMPATH_STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)

# The built-in scenarios: data/scenarios/*.json compiled in, byte for byte.
set(_scenarios pipeline-cleaning sediment-sampling rough-transect)  # the default first
set(_entries "")
foreach(name IN LISTS _scenarios)
  set(file ${PROJECT_SOURCE_DIR}/data/scenarios/${name}.json)
  file(READ ${file} text)
  string(APPEND _entries "    {\"${name}\", R\"aimpath_scenario(${text})aimpath_scenario\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
endforeach()
set(AIMPATH_BUILTIN_SCENARIOS "${_entries}")
configure_file(scenario_builtin.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/scenario_builtin.hpp @ONLY)

aimpath_module(rehearsal
  SOURCES
    site.cpp
    scenario.cpp
    sensors.cpp
    render.cpp
    rehearsal.cpp
    outputs.cpp
  DEPS aimpath::operation aimpath::sim
  PRIVATE_DEPS aimpath::link_checks aimpath::common)
target_include_directories(aimpath_rehearsal PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_include_directories(aimpath_rehearsal SYSTEM PRIVATE ${AIMPATH_STB_INCLUDE_DIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/scenarios DESTINATION ${CMAKE_INSTALL_DATADIR}/aimpath)
