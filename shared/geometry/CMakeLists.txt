add_library(kestrel_geometry pose2d.cc)
target_include_directories(kestrel_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_geometry PUBLIC Eigen3::Eigen)

if(KESTREL_BUILD_TESTS)
  kestrel_test(geometry_test SOURCES pose2d_test.cc LIBS kestrel_geometry)
endif()
