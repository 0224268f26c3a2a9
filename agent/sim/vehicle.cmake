# The twin's vehicle: rigid-body dynamics with contacts, the emulated flight controller, airflow
# gusts and the IMU (included from agent/CMakeLists.txt, paths relative to agent/).
add_library(kestrel_sim_vehicle STATIC sim/vehicle_dynamics.cc sim/flight_controller_sim.cc sim/airflow.cc
            sim/imu_sim.cc)
target_include_directories(kestrel_sim_vehicle PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_sim_vehicle PUBLIC kestrel_config Eigen3::Eigen)

if(KESTREL_BUILD_TESTS)
  kestrel_test(sim_vehicle_test
    SOURCES sim/vehicle_dynamics_test.cc sim/flight_controller_sim_test.cc sim/imu_sim_test.cc
            sim/vehicle_boiler_test.cc
    LIBS kestrel_sim_vehicle kestrel_agent_control kestrel_sim_world kestrel_testing)
endif()
