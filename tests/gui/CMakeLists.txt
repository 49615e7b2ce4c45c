# The console: its logic without a window (gui_tests), and end to end in a real window
# under Xvfb with Mesa's software renderer (Gui.ConsoleScreenshot).
aimpath_test(gui_tests
  SOURCES console_model_test.cpp camera_view_test.cpp camera_worker_test.cpp colour_scale_test.cpp arm_pose_test.cpp gamepad_test.cpp
          view_math_test.cpp script_test.cpp
  DEPS aimpath::gui_core aimpath::io aimpath::link)

find_package(PkgConfig REQUIRED)
pkg_check_modules(AIMPATH_STB REQUIRED IMPORTED_TARGET stb)
add_executable(screenshot_check screenshot_check.cpp)
target_link_libraries(screenshot_check PRIVATE aimpath::gui_core PkgConfig::AIMPATH_STB nlohmann_json::nlohmann_json)

find_program(XVFB_RUN xvfb-run REQUIRED)
add_test(NAME Gui.ConsoleScreenshot
         COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x800x24"
                 ${CMAKE_CURRENT_SOURCE_DIR}/console_screenshot.sh $<TARGET_FILE:aimpath>
                 $<TARGET_FILE:screenshot_check> ${CMAKE_CURRENT_BINARY_DIR}/console-screenshot)
set_tests_properties(Gui.ConsoleScreenshot PROPERTIES TIMEOUT 600)
if(AIMPATH_BUILD_SIM)
  # Live on the simulator: targets from its camera, execute to DONE over loopback UDP, the
  # reported joints at the plan's end, the video live, STOP to HOLD with the arm at rest.
  add_test(NAME Gui.ConsoleLive
           COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x800x24"
                   ${CMAKE_CURRENT_SOURCE_DIR}/console_live.sh $<TARGET_FILE:aimpath>
                   $<TARGET_FILE:screenshot_check> ${CMAKE_CURRENT_BINARY_DIR}/console-live)
  set_tests_properties(Gui.ConsoleLive PROPERTIES TIMEOUT 600)
endif()
if(AIMPATH_SANITIZE)
  # The whole console runs here, Mesa's driver in it. The driver, unloaded at exit, leaves
  # 112 bytes whose frames no longer belong to a module, so no suppression can name them:
  # this one test runs without the leak check (ASan's and UBSan's checks stay on). The
  # console's own logic is leak-checked in gui_tests, which need no GL.
  set_tests_properties(Gui.ConsoleScreenshot PROPERTIES
                       ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  if(AIMPATH_BUILD_SIM)
    set_tests_properties(Gui.ConsoleLive PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endif()
endif()
