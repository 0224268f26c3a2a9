# kestrel_camera_stabilization: NCC stabilization of the detail stream (paper section 3.5), and
# the lock of the stabilized detail on the tracked object (detail_target_lock.h).
add_library(kestrel_camera_stabilization camera/ncc_stabilizer.cc camera/detail_target_lock.cc)
target_include_directories(kestrel_camera_stabilization PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_camera_stabilization PUBLIC kestrel_camera_frame kestrel_geometry Eigen3::Eigen opencv_core
                      opencv_imgproc)

if(KESTREL_BUILD_TESTS)
  kestrel_test(camera_stabilization_test SOURCES camera/ncc_stabilizer_test.cc camera/detail_target_lock_test.cc
               LIBS kestrel_camera_stabilization kestrel_testing)
  # kestrel-stabilization-bench: time per 600x480 detail frame, gray and RGB, JSON with
  # --benchmark_format=json. Not part of the test run.
  if(KESTREL_BUILD_BENCHMARKS)
    add_executable(kestrel-stabilization-bench ${PROJECT_SOURCE_DIR}/tests/bench/stabilization_bench.cc)
    target_link_libraries(kestrel-stabilization-bench PRIVATE kestrel_camera_stabilization
                          benchmark::benchmark benchmark::benchmark_main)
  endif()
endif()
