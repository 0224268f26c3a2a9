# Interleaving overview and detail frames on one camera, and the images made from them
# (single-camera-interleaved-inspection.md, sections 3.2 and 4.2-4.3). Paths relative to agent/.
add_library(kestrel_camera_interleave camera/interleave_scheduler.cc camera/frame_processing.cc)
target_include_directories(kestrel_camera_interleave PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_camera_interleave PUBLIC kestrel_camera_frame PRIVATE opencv_core opencv_imgproc)

if(KESTREL_BUILD_TESTS)
  kestrel_test(camera_interleave_test
    SOURCES camera/interleave_scheduler_test.cc camera/frame_processing_test.cc
    LIBS kestrel_camera_interleave kestrel_testing)

  # kestrel-interleave-bench: the paper's Figure 7 for this pipeline (detail and overview rates
  # against 1..16 interleaved overviews, in sim time) and the adaptive choice, as JSON. Not a test.
  if(KESTREL_BUILD_BENCHMARKS)
    add_executable(kestrel-interleave-bench ${PROJECT_SOURCE_DIR}/tests/bench/interleave_bench.cc)
    target_compile_definitions(kestrel-interleave-bench PRIVATE KESTREL_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
    target_link_libraries(kestrel-interleave-bench PRIVATE kestrel_camera_interleave kestrel_sim_camera kestrel_sim_world
                          opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
  endif()
endif()
