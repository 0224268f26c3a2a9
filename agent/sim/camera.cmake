# The twin's inspection camera: the renderer (camera_sim), its pan-tilt mount, and the bridge that
# serves its frames through the real Aravis API (the in-process fake camera with the twin's fill).
# Aravis (C with GLib) stays inside aravis_fake_camera.cc: no header here includes it.
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)

add_library(kestrel_sim_camera STATIC sim/camera_sim.cc sim/camera_options.cc sim/pan_tilt_mount.cc
            sim/aravis_fake_camera.cc)
target_include_directories(kestrel_sim_camera PUBLIC ${PROJECT_SOURCE_DIR})
# Public: the agent's camera driver, handed the bridge's ArvCamera, calls Aravis itself.
target_link_libraries(kestrel_sim_camera PUBLIC kestrel_config kestrel_geometry Eigen3::Eigen PkgConfig::ARAVIS
                      Threads::Threads)

if(KESTREL_BUILD_TESTS)
  kestrel_test(sim_camera_test
    SOURCES sim/camera_sim_test.cc sim/aravis_fake_camera_test.cc
    LIBS kestrel_sim_camera kestrel_sim_world kestrel_testing)
endif()
