# Flight control: the flight modes and the loops that turn them into attitude commands.
add_library(kestrel_agent_control
            control/flown_path.cc
            control/mode_manager.cc
            control/pid.cc
            control/position_loop.cc
            control/velocity_loop.cc)
target_include_directories(kestrel_agent_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_agent_control PUBLIC kestrel_protocol Eigen3::Eigen)

if(KESTREL_BUILD_TESTS)
  # The twin's vehicle alone (dynamics and flight controller) is all the tests fly.
  kestrel_test(control_test
    SOURCES control/pid_test.cc control/position_loop_test.cc control/velocity_loop_test.cc
            control/mode_manager_test.cc
    LIBS kestrel_agent_control kestrel_sim_vehicle kestrel_testing)
endif()
