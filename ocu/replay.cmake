# kestrel_ocu_replay: recording the received session to a file, and replaying it as an agent on
# loopback so that every window works unchanged.
add_library(kestrel_ocu_replay
  model/replay_agent.cc
  model/replay_agent.h
  model/session_file.cc
  model/session_file.h
  model/session_recorder.cc
  model/session_recorder.h
  widgets/replay_controls.cc
  widgets/replay_controls.h
)
set_target_properties(kestrel_ocu_replay PROPERTIES AUTOMOC ON)
target_link_libraries(kestrel_ocu_replay PUBLIC kestrel_ocu_model kestrel_protocol Qt5::Widgets)

if(KESTREL_BUILD_TESTS)
  kestrel_test(session_file_test SOURCES model/session_file_test.cc
               LIBS kestrel_ocu_replay kestrel_testing)
  kestrel_qt_test(session_recorder_test SOURCES model/session_recorder_test.cc
                  LIBS kestrel_ocu_replay kestrel_ocu_testing Qt5::Test)
  kestrel_qt_test(replay_agent_test SOURCES model/replay_agent_test.cc
                  LIBS kestrel_ocu_replay kestrel_ocu_testing kestrel_testing Qt5::Test)
  kestrel_qt_test(replay_controls_test SOURCES widgets/replay_controls_test.cc
                  LIBS kestrel_ocu_replay kestrel_testing Qt5::Test OFFSCREEN)
endif()
