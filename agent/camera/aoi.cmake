# kestrel_camera_aoi: the object of interest in 3D, selected on the overview and tracked as the
# detail AOI (single-camera-interleaved-inspection.md, sections 3.3 and 3.4). Passive, no OpenCV.
add_library(kestrel_camera_aoi camera/aoi_selector.cc camera/aoi_tracker.cc)
target_include_directories(kestrel_camera_aoi PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_camera_aoi PUBLIC kestrel_camera_frame kestrel_geometry Eigen3::Eigen)

if(KESTREL_BUILD_TESTS)
  kestrel_test(camera_aoi_test
    SOURCES camera/aoi_selector_test.cc camera/aoi_tracker_test.cc
    LIBS kestrel_camera_aoi kestrel_testing)
endif()
