# kestrel_ocu_joystick: SDL2 joysticks (hotplug, Game Controller mapping), the pure axis pipeline,
# per-device settings, the calibration dialog and the on-screen virtual joystick.
find_package(SDL2 REQUIRED CONFIG)  # Debian's libsdl2-dev ships sdl2-config.cmake with SDL2::SDL2

add_library(kestrel_ocu_joystick
  input/joystick_devices.cc
  input/joystick_devices.h
  input/joystick_pipeline.cc
  input/joystick_pipeline.h
  input/joystick_settings.cc
  input/joystick_settings.h
  input/joystick_teleop.cc
  input/joystick_teleop.h
  input/virtual_point.cc
  input/virtual_point.h
  widgets/joystick_calibration_dialog.cc
  widgets/joystick_calibration_dialog.h
  widgets/virtual_joystick.cc
  widgets/virtual_joystick.h
)
set_target_properties(kestrel_ocu_joystick PROPERTIES AUTOMOC ON)
target_include_directories(kestrel_ocu_joystick PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_ocu_joystick
  PUBLIC kestrel_ocu_model kestrel_ocu_input Qt5::Widgets
  PRIVATE SDL2::SDL2)

if(KESTREL_BUILD_TESTS)
  kestrel_test(joystick_pipeline_test SOURCES input/joystick_pipeline_test.cc
               input/virtual_point_test.cc LIBS kestrel_ocu_joystick)
  kestrel_test(joystick_settings_test SOURCES input/joystick_settings_test.cc
               LIBS kestrel_ocu_joystick)
  # Real SDL with virtual joysticks; no display and no hardware needed.
  kestrel_qt_test(joystick_teleop_test SOURCES input/joystick_teleop_test.cc
                  LIBS kestrel_ocu_joystick SDL2::SDL2 Qt5::Test OFFSCREEN
                  ENV SDL_VIDEODRIVER=dummy SDL_AUDIODRIVER=dummy)
  kestrel_qt_test(joystick_calibration_dialog_test SOURCES widgets/joystick_calibration_dialog_test.cc
                  LIBS kestrel_ocu_joystick SDL2::SDL2 Qt5::Test OFFSCREEN
                  ENV SDL_VIDEODRIVER=dummy SDL_AUDIODRIVER=dummy)
  kestrel_qt_test(virtual_joystick_test SOURCES widgets/virtual_joystick_test.cc
                  LIBS kestrel_ocu_joystick Qt5::Test OFFSCREEN)
endif()
