# The agent never links Qt (ARCHITECTURE.md). One library per folder, the executable in app/.
# The digital twin (sim/) is a few libraries, each in its own fragment: world, vehicle, sensors,
# camera, IR tracking; kestrel_agent_sim gathers them.
add_library(kestrel_sim_world sim/world.cc sim/world_appearance.cc sim/world_grid_cast.cc sim/world_loader.cc)
target_include_directories(kestrel_sim_world PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_sim_world PUBLIC kestrel_config kestrel_geometry Eigen3::Eigen)

include(sim/vehicle.cmake)
include(sim/sensors.cmake)
include(sim/camera.cmake)
include(sim/ir.cmake)
include(slam/slam.cmake)

add_library(kestrel_agent_sim sim/twin.cc sim/twin_config.cc sim/truth_log.cc)
target_include_directories(kestrel_agent_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_agent_sim PUBLIC kestrel_sim_world kestrel_sim_vehicle kestrel_sim_sensors
                      kestrel_sim_camera kestrel_sim_ir kestrel_config)

include(control/control.cmake)
include(safety/safety.cmake)
include(camera/camera.cmake)

add_library(kestrel_agent_link link/operator_link.cc)
target_include_directories(kestrel_agent_link PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_agent_link PUBLIC kestrel_protocol)

add_library(kestrel_agent_core app/agent.cc app/agent_camera.cc app/agent_map.cc app/agent_safety.cc app/estimate_log.cc app/executors.cc app/loop_counters.cc app/mission_executor.cc
            app/parameters.cc app/run_report.cc)
target_include_directories(kestrel_agent_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(kestrel_agent_core PUBLIC KESTREL_RESOURCE_DIR="${PROJECT_SOURCE_DIR}/resources")
target_link_libraries(kestrel_agent_core PUBLIC kestrel_agent_sim kestrel_localization kestrel_agent_control kestrel_agent_safety kestrel_agent_link kestrel_camera_pipeline
                      kestrel_mission yaml-cpp nlohmann_json::nlohmann_json Threads::Threads)

add_executable(kestrel-agent app/main.cc)
target_link_libraries(kestrel-agent PRIVATE kestrel_agent_core)

if(KESTREL_BUILD_TESTS)
  kestrel_test(agent_test
    SOURCES app/parameters_test.cc app/mission_executor_test.cc
            link/operator_link_test.cc
    LIBS kestrel_agent_core kestrel_testing)
  kestrel_test(sim_world_test
    SOURCES sim/world_test.cc
    LIBS kestrel_sim_world kestrel_testing)
  kestrel_test(sim_twin_test
    SOURCES sim/twin_test.cc
    LIBS kestrel_agent_sim kestrel_testing)
endif()
