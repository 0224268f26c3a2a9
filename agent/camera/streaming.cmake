# kestrel_camera_streaming: what becomes of a frame after the pipeline — JPEG for the link, pacing
# against the link budget, and the lossless onboard archive of detail frames.
add_library(kestrel_camera_streaming camera/frame_encoder.cc camera/token_bucket.cc
            camera/frame_streamer.cc camera/detail_recorder.cc)
target_include_directories(kestrel_camera_streaming PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_camera_streaming PUBLIC kestrel_camera_frame opencv_core opencv_imgproc
                      opencv_imgcodecs nlohmann_json::nlohmann_json)

if(KESTREL_BUILD_TESTS)
  kestrel_test(camera_streaming_test
    SOURCES camera/frame_encoder_test.cc camera/token_bucket_test.cc camera/frame_streamer_test.cc
            camera/detail_recorder_test.cc
    LIBS kestrel_camera_streaming kestrel_testing)
endif()
