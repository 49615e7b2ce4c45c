# The operator console. gui_core: panel logic, the offline camera, view math and scripts
# (no GL, tested without a window). gui: the window (GLFW), panels (Dear ImGui), the
# OpenGL 3.3 core renderer and screenshots: the only target linking GL, GLFW and ImGui.
find_package(PkgConfig REQUIRED)
pkg_check_modules(AIMPATH_GUI_DEPS REQUIRED IMPORTED_TARGET glfw3 imgui stb gl)

add_library(aimpath_gui_core STATIC
  console_model.cpp
  arm_pose.cpp
  camera_view.cpp
  camera_worker.cpp
  colour_scale.cpp
  gamepad.cpp
  mesh_lod.cpp
  script.cpp
  view_math.cpp)
add_library(aimpath::gui_core ALIAS aimpath_gui_core)
target_include_directories(aimpath_gui_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_compile_options(aimpath_gui_core PRIVATE -Wall -Wextra)
target_link_libraries(aimpath_gui_core PUBLIC aimpath::operation Threads::Threads)
# The live mode (console --sim): the simulator on a thread of the console's (docs/console.md).
if(AIMPATH_BUILD_SIM)
  target_sources(aimpath_gui_core PRIVATE live_sim.cpp)
  target_link_libraries(aimpath_gui_core PUBLIC aimpath::rehearsal)
  target_compile_definitions(aimpath_gui_core PUBLIC AIMPATH_GUI_HAS_SIM)
endif()

add_library(aimpath_gui STATIC
  console.cpp
  console_scene.cpp
  console_panels.cpp
  renderer.cpp
  screenshot.cpp)
add_library(aimpath::gui ALIAS aimpath_gui)
target_compile_options(aimpath_gui PRIVATE -Wall -Wextra)
target_link_libraries(aimpath_gui PUBLIC aimpath::gui_core PRIVATE PkgConfig::AIMPATH_GUI_DEPS nlohmann_json::nlohmann_json)
