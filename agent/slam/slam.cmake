# The agent's localization (slam/): wall lines from each scan, FastSLAM on the plane with a
# scan-matching proposal, the velocity EKF, altitude with levels; and kestrel-slam-eval, which runs
# the same code on recorded CARMEN logs.
add_library(kestrel_slam_lines STATIC slam/line_extraction.cc)
target_include_directories(kestrel_slam_lines PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_slam_lines PUBLIC kestrel_config kestrel_geometry Eigen3::Eigen)

add_library(kestrel_slam_filters STATIC slam/altitude_estimator.cc slam/range_surface.cc
            slam/velocity_ekf.cc)
target_include_directories(kestrel_slam_filters PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_slam_filters PUBLIC kestrel_config Eigen3::Eigen)

add_library(kestrel_slam STATIC slam/wall_landmark.cc slam/occupancy_grid.cc slam/scan_matcher.cc
            slam/planar_slam.cc)
target_include_directories(kestrel_slam PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_slam PUBLIC kestrel_slam_lines kestrel_slam_filters kestrel_config
                      kestrel_geometry Eigen3::Eigen)

add_library(kestrel_localization STATIC slam/localization.cc)
target_include_directories(kestrel_localization PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_localization PUBLIC kestrel_slam kestrel_slam_filters kestrel_config yaml-cpp)

add_library(kestrel_slam_eval STATIC slam/eval/carmen_log.cc slam/eval/relation_metric.cc)
target_include_directories(kestrel_slam_eval PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_slam_eval PUBLIC kestrel_geometry Eigen3::Eigen)

# --map-out writes a PNG through OpenCV (the camera pipeline's library).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_executable(kestrel-slam-eval slam/eval/slam_eval_main.cc)
target_link_libraries(kestrel-slam-eval PRIVATE kestrel_slam kestrel_slam_eval nlohmann_json::nlohmann_json
                      opencv_core opencv_imgproc opencv_imgcodecs)

if(KESTREL_BUILD_TESTS)
  kestrel_test(slam_lines_test SOURCES slam/line_extraction_test.cc
               LIBS kestrel_slam_lines kestrel_sim_world kestrel_sim_sensors kestrel_testing)
  kestrel_test(slam_filters_test SOURCES slam/altitude_estimator_test.cc slam/range_surface_test.cc
               slam/velocity_ekf_test.cc
               LIBS kestrel_slam_filters)
  kestrel_test(slam_test SOURCES slam/wall_landmark_test.cc slam/occupancy_grid_test.cc
               slam/scan_matcher_test.cc slam/planar_slam_test.cc LIBS kestrel_slam yaml-cpp)
  kestrel_test(localization_test SOURCES slam/localization_test.cc
               LIBS kestrel_localization kestrel_agent_sim kestrel_agent_control kestrel_testing)
  kestrel_test(slam_eval_test SOURCES slam/eval/carmen_log_test.cc slam/eval/relation_metric_test.cc
               LIBS kestrel_slam_eval)
endif()
