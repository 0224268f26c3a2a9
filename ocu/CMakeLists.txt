# The operator control unit: model (Qt Core only), input, widgets, app, and their tests.
find_package(Qt5 5.15 REQUIRED COMPONENTS Core Gui Widgets Test)

# GLib (via Aravis) names struct members `signals`; every Qt target uses Q_SIGNALS/Q_SLOTS/Q_EMIT.
add_compile_definitions(QT_NO_KEYWORDS)

# The Qt-free link core, for end-to-end tests and benchmarks that must not pull in Qt.
add_library(kestrel_ocu_link model/vehicle_link.cc model/vehicle_link.h)
target_include_directories(kestrel_ocu_link PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_ocu_link PUBLIC kestrel_protocol)

add_library(kestrel_ocu_model
  model/link_client.cc
  model/link_client.h
  model/mission_runner.cc
  model/mission_runner.h
  model/parameter_table.cc
  model/parameter_table.h
  model/vehicle_state_model.cc
  model/vehicle_state_model.h
)
set_target_properties(kestrel_ocu_model PROPERTIES AUTOMOC ON)
target_link_libraries(kestrel_ocu_model PUBLIC kestrel_ocu_link kestrel_mission Qt5::Core)

add_library(kestrel_ocu_input
  input/keyboard_teleop.cc
  input/keyboard_teleop.h
  input/keyboard_teleop_filter.cc
  input/keyboard_teleop_filter.h
)
set_target_properties(kestrel_ocu_input PROPERTIES AUTOMOC ON)
target_include_directories(kestrel_ocu_input PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_ocu_input PUBLIC Qt5::Widgets)

add_library(kestrel_ocu_widgets
  widgets/event_log.cc
  widgets/event_log.h
  widgets/link_status.cc
  widgets/link_status.h
  widgets/parameters_panel.cc
  widgets/parameters_panel.h
  widgets/polar_view.cc
  widgets/polar_view.h
  widgets/vehicle_panel.cc
  widgets/vehicle_panel.h
)
set_target_properties(kestrel_ocu_widgets PROPERTIES AUTOMOC ON)
target_link_libraries(kestrel_ocu_widgets PUBLIC kestrel_ocu_model Qt5::Widgets)

# Everything of the executable but main(), so GUI tests can build the real MainWindow.
add_library(kestrel_ocu_app
  app/command_line.cc
  app/command_line.h
  app/connect_dialog.cc
  app/connect_dialog.h
  app/connection.cc
  app/connection.h
  app/headless_mission.cc
  app/headless_mission.h
  app/main_window.cc
  app/main_window.h
)
set_target_properties(kestrel_ocu_app PROPERTIES AUTOMOC ON)
target_link_libraries(kestrel_ocu_app PUBLIC kestrel_ocu_widgets kestrel_ocu_input kestrel_ocu_model
                      kestrel_ocu_video kestrel_ocu_alarms kestrel_ocu_joystick kestrel_ocu_map3d
                      kestrel_ocu_replay)

add_executable(kestrel-ocu app/main.cc)
set_target_properties(kestrel-ocu PROPERTIES AUTOMOC ON)
target_link_libraries(kestrel-ocu PRIVATE kestrel_ocu_app)

if(KESTREL_BUILD_TESTS)
  # A simulated agent on a real loopback socket, for model and GUI tests (Qt-free).
  add_library(kestrel_ocu_testing testing/fake_agent.cc testing/fake_agent.h)
  target_include_directories(kestrel_ocu_testing PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(kestrel_ocu_testing PUBLIC kestrel_protocol)

  # kestrel_qt_test(NAME SOURCES ... LIBS ... [OFFSCREEN] [ENV K=V ...]): like kestrel_test, but the
  # test file writes its own main() (to construct the QCoreApplication/QApplication), so no
  # gtest_main. OFFSCREEN runs it on Qt's offscreen platform, without a display.
  function(kestrel_qt_test name)
    cmake_parse_arguments(T "OFFSCREEN" "" "SOURCES;LIBS;ENV" ${ARGN})
    if(T_OFFSCREEN)
      list(APPEND T_SOURCES ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/testing/offscreen_sanitizer_options.cc)
      list(APPEND T_ENV QT_QPA_PLATFORM=offscreen)
    endif()
    add_executable(${name} ${T_SOURCES})
    set_target_properties(${name} PROPERTIES AUTOMOC ON)
    target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES TIMEOUT 300
                         ENVIRONMENT "KESTREL_SOURCE_DIR=${PROJECT_SOURCE_DIR};${T_ENV}")
  endfunction()

  kestrel_test(keyboard_teleop_test SOURCES input/keyboard_teleop_test.cc LIBS kestrel_ocu_input)
  kestrel_test(mission_runner_test SOURCES model/mission_runner_test.cc
               LIBS kestrel_ocu_model kestrel_ocu_testing GTest::gmock)
  kestrel_qt_test(keyboard_teleop_filter_test SOURCES input/keyboard_teleop_filter_test.cc
                  LIBS kestrel_ocu_input Qt5::Test OFFSCREEN)
  kestrel_qt_test(link_client_test SOURCES model/link_client_test.cc
                  LIBS kestrel_ocu_model kestrel_ocu_testing Qt5::Test)
  kestrel_qt_test(polar_view_test SOURCES widgets/polar_view_test.cc
                  LIBS kestrel_ocu_widgets kestrel_ocu_testing OFFSCREEN)
  kestrel_qt_test(ocu_app_test SOURCES app/app_test.cc LIBS kestrel_ocu_app
                  OFFSCREEN)
  # The status widgets (link status, vehicle panel) share link_status_test.cc's main.
  kestrel_qt_test(status_widgets_test SOURCES widgets/link_status_test.cc
                  widgets/vehicle_panel_test.cc
                  LIBS kestrel_ocu_widgets kestrel_ocu_testing OFFSCREEN)
endif()

# The operator's capabilities, one fragment each (libraries and their tests); the app links them.
include(video.cmake)     # kestrel_ocu_video: the overview and detail streams, AOI selection, gallery
include(alarms.cmake)    # kestrel_ocu_alarms: alarm state machine, banner, sounds
include(joystick.cmake)  # kestrel_ocu_joystick: SDL2 joysticks, calibration, virtual joystick
include(map3d.cmake)     # kestrel_ocu_map3d: the VTK 3D view of the map
include(replay.cmake)  # kestrel_ocu_replay: recording the received session and replaying it
