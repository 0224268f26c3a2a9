# Cross-component tests: end to end over loopback, GUI under Xvfb; benchmarks.
if(TARGET kestrel_ocu_link)
  kestrel_test(e2e_link_test SOURCES e2e_link_test.cc LIBS kestrel_agent_core kestrel_ocu_link kestrel_testing)
  # The agent in the twin with an OCU: alarm latency, hovering by a wall, a link cut and the return.
  kestrel_test(failsafe_twin_test SOURCES failsafe_twin_test.cc LIBS kestrel_agent_core kestrel_ocu_link kestrel_testing)
  kestrel_test(camera_twin_test SOURCES camera_twin_test.cc LIBS kestrel_agent_core kestrel_ocu_link kestrel_testing)
endif()

include(gui.cmake)

# The agent binary end to end: a headless lockstep run writes its report, twice identically.
add_test(NAME agent_headless_report
         COMMAND ${CMAKE_COMMAND} -DAGENT=$<TARGET_FILE:kestrel-agent> -DWORK=${CMAKE_CURRENT_BINARY_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/agent_headless_report.cmake)

# kestrel-slam-eval end to end on a real log excerpt: the JSON, the poses, the map, the exit codes.
add_test(NAME slam_eval_e2e
         COMMAND ${CMAKE_COMMAND} -DEVAL=$<TARGET_FILE:kestrel-slam-eval> -DSOURCE=${PROJECT_SOURCE_DIR}
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/slam_eval_e2e.cmake)

if(KESTREL_BUILD_BENCHMARKS)
  # kestrel-bench: Google Benchmark, JSON with --benchmark_format=json. Not part of the test run.
  if(TARGET kestrel_ocu_link)
    add_executable(kestrel-bench bench/protocol_bench.cc bench/loopback_command_bench.cc)
    target_compile_definitions(kestrel-bench PRIVATE KESTREL_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
    target_link_libraries(kestrel-bench PRIVATE kestrel_agent_core kestrel_ocu_link kestrel_testing benchmark::benchmark benchmark::benchmark_main)
  endif()

  # kestrel-twin-bench: the digital twin's speed (lockstep sensor suite, camera rendering), JSON with
  # --benchmark_format=json. Not part of the test run.
  add_executable(kestrel-twin-bench bench/twin_lockstep_bench.cc bench/camera_render_bench.cc)
  target_compile_definitions(kestrel-twin-bench PRIVATE KESTREL_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
  target_link_libraries(kestrel-twin-bench PRIVATE kestrel_agent_core kestrel_testing benchmark::benchmark benchmark::benchmark_main)

  # kestrel-slam-bench: the planar SLAM's cost per scan of the twin's laser in the boiler, for 10, 30
  # and 100 particles and both proposals, JSON with --benchmark_format=json. Not part of the test run.
  add_executable(kestrel-slam-bench bench/slam_bench.cc)
  target_compile_definitions(kestrel-slam-bench PRIVATE KESTREL_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
  target_link_libraries(kestrel-slam-bench PRIVATE kestrel_slam kestrel_agent_sim kestrel_testing benchmark::benchmark benchmark::benchmark_main)

  # kestrel-collision-bench: the collision guard from scan in to alarm out (AddScan of the twin's
  # 1081 beams, Update, Limit, TakeLevelChanges), JSON with --benchmark_format=json. Not part of the
  # test run.
  add_executable(kestrel-collision-bench bench/collision_bench.cc)
  target_link_libraries(kestrel-collision-bench PRIVATE kestrel_agent_safety benchmark::benchmark benchmark::benchmark_main)
endif()

# Collision avoidance in the twin (avoidance_twin_test.cc): one ctest entry per scenario, so that
# they run side by side; each flies KESTREL_AVOIDANCE_SEEDS seeds (1 by default: CI time under ASan;
# 50 for the evaluation). The test suite flies the hardest speed of each approach (2 m/s head-on,
# 1 m/s at 45°); the other speeds carry the label "evaluation", which packaging/test.sh leaves out
# and `ctest -L avoidance` includes.
add_executable(avoidance_twin_test avoidance_twin_test.cc)
target_link_libraries(avoidance_twin_test PRIVATE kestrel_agent_core kestrel_testing GTest::gtest GTest::gtest_main)
foreach(scenario HeadOn05 HeadOn10 HeadOn20 Oblique05 Oblique10 Oblique20 Corner10 Banister05 MovingCart05 OncomingCart
                 Ceiling05)
  set(labels avoidance)
  if(scenario MATCHES "^(HeadOn05|HeadOn10|Oblique05|Oblique20)$")
    list(APPEND labels evaluation)
  endif()
  add_test(NAME avoidance_${scenario} COMMAND avoidance_twin_test --gtest_filter=Twin/AvoidanceTest.*/${scenario})
  set_tests_properties(avoidance_${scenario} PROPERTIES TIMEOUT 900 LABELS "${labels}"
                       ENVIRONMENT "KESTREL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
