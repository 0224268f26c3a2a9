# The inspector's video: the overview and detail streams, AOI selection, stills and their gallery.

# Geometry, stills and status texts: Qt Core only, so its test runs without widgets.
add_library(kestrel_ocu_video_model model/video_model.cc model/video_model.h)
target_link_libraries(kestrel_ocu_video_model PUBLIC kestrel_ocu_model Qt5::Core)

add_library(kestrel_ocu_video
  app/inspection_window.cc
  app/inspection_window.h
  widgets/detail_gallery.cc
  widgets/detail_gallery.h
  widgets/video_view.cc
  widgets/video_view.h
)
set_target_properties(kestrel_ocu_video PROPERTIES AUTOMOC ON)
target_link_libraries(kestrel_ocu_video PUBLIC kestrel_ocu_video_model kestrel_ocu_model Qt5::Widgets)

if(KESTREL_BUILD_TESTS)
  kestrel_test(video_model_test SOURCES model/video_model_test.cc LIBS kestrel_ocu_video_model)
  kestrel_qt_test(video_view_test SOURCES widgets/video_view_test.cc
                  LIBS kestrel_ocu_video Qt5::Test OFFSCREEN)
  kestrel_qt_test(detail_gallery_test SOURCES widgets/detail_gallery_test.cc
                  LIBS kestrel_ocu_video Qt5::Test OFFSCREEN)
  kestrel_qt_test(inspection_window_test SOURCES app/inspection_window_test.cc
                  LIBS kestrel_ocu_video kestrel_ocu_testing Qt5::Test OFFSCREEN)
endif()
