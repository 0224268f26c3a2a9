# kestrel_ocu_alarms: the alarm state machine (Qt Core), its banner and its sounds, and their tests.
find_package(Qt5 5.15 REQUIRED COMPONENTS Multimedia)

# The state machine alone, Qt Core only, so that its test runs headless without widgets.
add_library(kestrel_ocu_alarm_model model/alarm_model.cc model/alarm_model.h)
set_target_properties(kestrel_ocu_alarm_model PROPERTIES AUTOMOC ON)
target_link_libraries(kestrel_ocu_alarm_model PUBLIC kestrel_ocu_model Qt5::Core)

add_library(kestrel_ocu_alarms
  widgets/alarm_banner.cc
  widgets/alarm_banner.h
  widgets/alarm_sound.cc
  widgets/alarm_sound.h
  ${PROJECT_SOURCE_DIR}/resources/sounds/sounds.qrc
)
set_target_properties(kestrel_ocu_alarms PROPERTIES AUTOMOC ON AUTORCC ON)
target_link_libraries(kestrel_ocu_alarms PUBLIC kestrel_ocu_alarm_model kestrel_ocu_model Qt5::Widgets
                      Qt5::Multimedia)

if(KESTREL_BUILD_TESTS)
  kestrel_qt_test(alarm_model_test SOURCES model/alarm_model_test.cc
                  LIBS kestrel_ocu_alarm_model)
  kestrel_qt_test(alarm_banner_test SOURCES widgets/alarm_banner_test.cc
                  LIBS kestrel_ocu_alarms Qt5::Test OFFSCREEN)
  kestrel_qt_test(alarm_sound_test SOURCES widgets/alarm_sound_test.cc
                  LIBS kestrel_ocu_alarms Qt5::Test OFFSCREEN)
endif()
