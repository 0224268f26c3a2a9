# The agent never links Qt (ARCHITECTURE.md). One library per folder, the executable in app/.
add_library(kestrel_agent_sim sim/world.cc sim/vehicle_sim.cc sim/laser_sim.cc)
target_include_directories(kestrel_agent_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_agent_sim PUBLIC kestrel_geometry yaml-cpp)

add_library(kestrel_agent_control control/mode_manager.cc)
target_include_directories(kestrel_agent_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_agent_control PUBLIC kestrel_protocol Eigen3::Eigen)

add_library(kestrel_agent_link link/operator_link.cc)
target_include_directories(kestrel_agent_link PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_agent_link PUBLIC kestrel_protocol)

add_library(kestrel_agent_core app/agent.cc app/executors.cc app/loop_counters.cc app/parameters.cc app/run_report.cc)
target_include_directories(kestrel_agent_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(kestrel_agent_core PUBLIC KESTREL_RESOURCE_DIR="${PROJECT_SOURCE_DIR}/resources")
target_link_libraries(kestrel_agent_core PUBLIC kestrel_agent_sim kestrel_agent_control kestrel_agent_link
                      yaml-cpp nlohmann_json::nlohmann_json Threads::Threads)

add_executable(kestrel-agent app/main.cc)
target_link_libraries(kestrel-agent PRIVATE kestrel_agent_core)

if(KESTREL_BUILD_TESTS)
  kestrel_test(agent_test
    SOURCES app/parameters_test.cc control/mode_manager_test.cc link/operator_link_test.cc
            sim/world_test.cc sim/vehicle_sim_test.cc sim/laser_sim_test.cc
    LIBS kestrel_agent_core kestrel_testing)
endif()
