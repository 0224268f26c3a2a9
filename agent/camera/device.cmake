# kestrel_camera_device: the camera device stage (camera_device.h) and its Aravis driver
# (aravis_camera.h). Aravis and GLib stay inside aravis_camera.cc; PkgConfig::ARAVIS was found by
# sim/camera.cmake.
add_library(kestrel_camera_device camera/aravis_camera.cc)
target_include_directories(kestrel_camera_device PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_camera_device PUBLIC kestrel_camera_frame kestrel_protocol
                      PRIVATE PkgConfig::ARAVIS)

if(KESTREL_BUILD_TESTS)
  kestrel_test(camera_device_test
    SOURCES camera/aravis_camera_test.cc
    LIBS kestrel_camera_device kestrel_sim_camera kestrel_sim_world kestrel_testing)
endif()
