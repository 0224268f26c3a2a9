# Safety: collision avoidance from the raw laser scan and the range sensors, and the failsafes.
add_library(kestrel_agent_safety safety/collision_options.cc safety/range_ttc_filter.cc
            safety/collision_guard.cc safety/half_plane_projection.cc safety/failsafe.cc)
target_include_directories(kestrel_agent_safety PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_agent_safety PUBLIC kestrel_protocol Eigen3::Eigen)

if(KESTREL_BUILD_TESTS)
  kestrel_test(safety_test
    SOURCES safety/collision_options_test.cc safety/range_ttc_filter_test.cc
            safety/collision_guard_test.cc safety/failsafe_test.cc
    LIBS kestrel_agent_safety kestrel_testing)
endif()
