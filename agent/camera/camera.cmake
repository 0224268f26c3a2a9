# The camera pipeline (single-camera-interleaved-inspection.md), one library per stage; the frame
# types they pass are kestrel_camera_frame. OpenCV does the pixel work (pyramid, demosaic, NCC,
# JPEG/PNG); Aravis stays inside the device stage.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_library(kestrel_camera_frame camera/camera_frame.cc)
target_include_directories(kestrel_camera_frame PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_camera_frame PUBLIC kestrel_geometry Eigen3::Eigen)

include(camera/device.cmake)         # kestrel_camera_device: the GenICam camera through Aravis
include(camera/interleave.cmake)     # kestrel_camera_interleave: overview/detail scheduling, images
include(camera/aoi.cmake)            # kestrel_camera_aoi: AOI selection and tracking in 3D
include(camera/stabilization.cmake)  # kestrel_camera_stabilization: NCC stabilization
include(camera/streaming.cmake)      # kestrel_camera_streaming: encoding, pacing, recording

# The runnable module that strings the stages together on the camera's thread.
add_library(kestrel_camera_pipeline camera/camera_pipeline.cc)
target_include_directories(kestrel_camera_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_camera_pipeline PUBLIC kestrel_camera_device kestrel_camera_interleave
                      kestrel_camera_aoi kestrel_camera_stabilization kestrel_camera_streaming
                      kestrel_protocol Threads::Threads)
