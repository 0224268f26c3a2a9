# GUI tests under Xvfb: the real OCU main window against the real agent (and a fake one).
# Included from tests/CMakeLists.txt; needs the OCU (KESTREL_BUILD_OCU) and, for the real-agent
# case, the kestrel-agent target.
include_guard(GLOBAL)

if(TARGET kestrel_ocu_app AND TARGET kestrel_ocu_testing)
  # Qt's imported targets are local to ocu/; this directory needs its own.
  find_package(Qt5 5.15 REQUIRED COMPONENTS Core Gui Widgets)
  add_executable(gui_ocu_agent_test ${CMAKE_CURRENT_LIST_DIR}/gui_ocu_agent_test.cc)
  target_compile_definitions(gui_ocu_agent_test PRIVATE QT_NO_KEYWORDS
                             KESTREL_SOURCE_DIR_DEFAULT="${kestrel_SOURCE_DIR}")
  target_link_libraries(gui_ocu_agent_test PRIVATE kestrel_ocu_app kestrel_ocu_testing GTest::gtest)
  if(TARGET kestrel-agent)
    target_compile_definitions(gui_ocu_agent_test PRIVATE KESTREL_AGENT_BINARY="$<TARGET_FILE:kestrel-agent>")
    add_dependencies(gui_ocu_agent_test kestrel-agent)
  endif()
  find_program(KESTREL_XVFB_RUN xvfb-run)
  if(KESTREL_XVFB_RUN)
    add_test(NAME gui_ocu_agent_test
             COMMAND ${KESTREL_XVFB_RUN} -a -s "-screen 0 1280x1024x24" $<TARGET_FILE:gui_ocu_agent_test>)
  else()
    add_test(NAME gui_ocu_agent_test COMMAND gui_ocu_agent_test)  # then it needs a DISPLAY
  endif()
  # Screenshots (gui_ocu_*.png) and the agent's log land in the build directory. It draws the 3D
  # map with OpenGL: Mesa's software driver leaks a few bytes and is unloaded at exit, where
  # LeakSanitizer can neither name nor suppress them, so leak detection is off for this test
  # (address errors still abort).
  set_tests_properties(gui_ocu_agent_test PROPERTIES TIMEOUT 120
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                       ENVIRONMENT "KESTREL_SOURCE_DIR=${kestrel_SOURCE_DIR};QT_QPA_PLATFORM=xcb;ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
endif()

# The parameters panel against the real agent in the twin, in process and in lockstep (offscreen).
if(TARGET kestrel_ocu_widgets AND TARGET kestrel_agent_core)
  add_executable(ocu_parameters_test ${CMAKE_CURRENT_LIST_DIR}/ocu_parameters_test.cc
                 ${PROJECT_SOURCE_DIR}/ocu/testing/offscreen_sanitizer_options.cc)
  target_compile_definitions(ocu_parameters_test PRIVATE QT_NO_KEYWORDS)
  target_link_libraries(ocu_parameters_test PRIVATE kestrel_ocu_widgets kestrel_agent_core
                        kestrel_testing GTest::gtest)
  add_test(NAME ocu_parameters_test COMMAND ocu_parameters_test)
  set_tests_properties(ocu_parameters_test PROPERTIES TIMEOUT 300
                       ENVIRONMENT "KESTREL_SOURCE_DIR=${PROJECT_SOURCE_DIR};QT_QPA_PLATFORM=offscreen")
endif()

# kestrel-ocu-gui-bench: both windows and the 3D map under the load of a flight (40 Hz scans, 10 fps
# overview, 1 fps detail, a million-point cloud); frame times and input-to-command latency, JSON.
# Needs a display (xvfb-run). Not part of the test run.
if(TARGET kestrel_ocu_app AND TARGET kestrel_ocu_testing AND KESTREL_BUILD_BENCHMARKS)
  find_package(Qt5 5.15 REQUIRED COMPONENTS Test)
  add_executable(kestrel-ocu-gui-bench ${CMAKE_CURRENT_LIST_DIR}/bench/ocu_gui_bench.cc)
  target_compile_definitions(kestrel-ocu-gui-bench PRIVATE QT_NO_KEYWORDS)
  target_link_libraries(kestrel-ocu-gui-bench PRIVATE kestrel_ocu_app kestrel_ocu_testing Qt5::Test)
endif()
