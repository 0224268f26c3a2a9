add_library(kestrel_geometry pose2d.cc)
target_include_directories(kestrel_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_geometry PUBLIC Eigen3::Eigen)

if(KESTREL_BUILD_TESTS)
  kestrel_test(geometry_test SOURCES pose2d_test.cc LIBS kestrel_geometry)
endif()

# The camera's pinhole model (the twin's renderer and the agent's camera pipeline).
target_sources(kestrel_geometry PRIVATE pinhole_camera.cc)
if(KESTREL_BUILD_TESTS)
  kestrel_test(pinhole_camera_test SOURCES pinhole_camera_test.cc LIBS kestrel_geometry)
endif()

# The inspection camera's pan-tilt head: where the camera looks from, for the twin and the agent.
target_sources(kestrel_geometry PRIVATE camera_mount.cc)
if(KESTREL_BUILD_TESTS)
  kestrel_test(camera_mount_test SOURCES camera_mount_test.cc LIBS kestrel_geometry)
endif()
