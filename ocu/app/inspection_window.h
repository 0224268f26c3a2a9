#pragma once
// The inspector's window (confined-space-lrf-inspection.md, "Teleoperation interface": one window
// for the visual inspection, one for the navigation): the overview, where the object of interest
// is selected, the stabilized detail beside it, the camera requests, the stills, and the camera
// pipeline's state. It only lays out and connects; the state lives in the LinkClient.

#include <QWidget>
#include <vector>

#include "ocu/model/link_client.h"
#include "ocu/widgets/detail_gallery.h"
#include "ocu/widgets/video_view.h"

class QComboBox;
class QLabel;
class QPushButton;

namespace kestrel::ocu::app {

class InspectionWindow : public QWidget {
  Q_OBJECT

 public:
  // An AOI size the inspector can choose ("zoom"), in sensor pixels.
  struct AoiSizePreset {
    uint16_t width_px;
    uint16_t height_px;
    const char* label;
  };
  // The presets, narrowest (most zoomed in) first; kDefaultAoiSize is the agent's default.
  static const std::vector<AoiSizePreset>& AoiSizePresets();
  static constexpr int kDefaultAoiSize = 1;

  // Builds the window on link, which must outlive it.
  explicit InspectionWindow(model::LinkClient* link, QWidget* parent = nullptr);

  widgets::VideoView* overviewView() const { return overview_view_; }
  widgets::VideoView* detailView() const { return detail_view_; }
  widgets::DetailGallery* gallery() const { return gallery_; }
  QPushButton* captureStillButton() const { return capture_still_button_; }
  QPushButton* recordButton() const { return record_button_; }
  QPushButton* clearAoiButton() const { return clear_aoi_button_; }
  QComboBox* aoiSizeBox() const { return aoi_size_box_; }
  // The status line as shown: interleave, rates, link, AOI, recording and problems, " |
  // "-separated.
  QString statusText() const;

 private:
  void SendCamera(protocol::CameraCommandType type);
  void SendAoiSize(int preset_index);
  void ToggleRecording();
  void OnCameraStatus();
  void OnCameraCommandAnswered(int command_type, bool accepted, const QString& reason);

  model::LinkClient* link_;
  widgets::VideoView* overview_view_;
  widgets::VideoView* detail_view_;
  widgets::DetailGallery* gallery_;
  QPushButton* capture_still_button_;
  QPushButton* record_button_;
  QPushButton* clear_aoi_button_;
  QComboBox* aoi_size_box_;
  QLabel* interleave_label_;
  QLabel* rates_label_;
  QLabel* link_label_;
  QLabel* aoi_label_;
  QLabel* recording_label_;
  QLabel* problem_label_;
  bool recording_ = false;  // as the agent last reported it
};

}  // namespace kestrel::ocu::app
