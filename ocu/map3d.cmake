# The 3D view of the map (VTK 9 in Qt 5), its test under Xvfb and its benchmark; and the map's
# end-to-end test over the link (the agent's MapUpdate into VehicleLink).
find_package(VTK REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonTransforms FiltersSources GUISupportQt InteractionStyle
  RenderingCore RenderingFreeType RenderingOpenGL2)

add_library(kestrel_ocu_map3d widgets/map_view_3d.cc widgets/map_view_3d.h)
set_target_properties(kestrel_ocu_map3d PROPERTIES AUTOMOC ON)
target_include_directories(kestrel_ocu_map3d PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kestrel_ocu_map3d PUBLIC kestrel_geometry Qt5::Widgets ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS kestrel_ocu_map3d MODULES ${VTK_LIBRARIES})

if(KESTREL_BUILD_TESTS)
  find_program(KESTREL_XVFB_RUN xvfb-run)
  # Real OpenGL (Mesa under Xvfb): the test reads back what the view drew.
  add_executable(map_view_3d_test widgets/map_view_3d_test.cc)
  set_target_properties(map_view_3d_test PROPERTIES AUTOMOC ON)
  target_link_libraries(map_view_3d_test PRIVATE kestrel_ocu_map3d Qt5::Test GTest::gtest)
  if(KESTREL_XVFB_RUN)
    add_test(NAME map_view_3d_test
             COMMAND ${KESTREL_XVFB_RUN} -a -s "-screen 0 1280x1024x24" $<TARGET_FILE:map_view_3d_test>)
  else()
    add_test(NAME map_view_3d_test COMMAND map_view_3d_test)  # then it needs a DISPLAY
  endif()
  # Mesa's software GL driver leaks a few bytes and is unloaded at exit, where LeakSanitizer can
  # neither name nor suppress them: leak detection off for this OpenGL test (errors still abort).
  set_tests_properties(map_view_3d_test PROPERTIES TIMEOUT 300
                       ENVIRONMENT "QT_QPA_PLATFORM=xcb;ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")

  kestrel_test(map_link_test SOURCES ${PROJECT_SOURCE_DIR}/tests/map_link_test.cc
               LIBS kestrel_agent_core kestrel_ocu_link kestrel_testing)

  if(KESTREL_BUILD_BENCHMARKS)
    # kestrel-map3d-bench: frame time at 1 million cloud points, JSON; needs a display. Not a test.
    add_executable(kestrel-map3d-bench ${PROJECT_SOURCE_DIR}/tests/bench/map_view_3d_bench.cc)
    target_link_libraries(kestrel-map3d-bench PRIVATE kestrel_ocu_map3d Qt5::Test)
  endif()
endif()
