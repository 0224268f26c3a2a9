# Flight control: the flight modes and the loops that turn them into attitude commands.
add_library(kestrel_agent_control control/mode_manager.cc control/velocity_controller.cc)
target_include_directories(kestrel_agent_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_agent_control PUBLIC kestrel_protocol Eigen3::Eigen)
