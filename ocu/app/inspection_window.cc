#include "ocu/app/inspection_window.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDateTime>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSplitter>
#include <QVBoxLayout>

namespace kestrel::ocu::app {

const std::vector<InspectionWindow::AoiSizePreset>& InspectionWindow::AoiSizePresets() {
  // Multiples of the Bayer grid; 600 × 480 is the paper's detail (section 4.2).
  static const std::vector<AoiSizePreset> kPresets = {
      {400, 320, "Zoom 1.5× (400 × 320 px)"},
      {600, 480, "Zoom 1× (600 × 480 px)"},
      {900, 720, "Zoom 0.67× (900 × 720 px)"},
      {1200, 960, "Zoom 0.5× (1200 × 960 px)"},
  };
  return kPresets;
}

InspectionWindow::InspectionWindow(model::LinkClient* link, QWidget* parent)
    : QWidget(parent),
      link_(link),
      overview_view_(new widgets::VideoView),
      detail_view_(new widgets::VideoView),
      gallery_(new widgets::DetailGallery),
      capture_still_button_(new QPushButton(tr("Capture still"))),
      record_button_(new QPushButton(tr("Start recording"))),
      clear_aoi_button_(new QPushButton(tr("Clear AOI"))),
      aoi_size_box_(new QComboBox),
      interleave_label_(new QLabel),
      rates_label_(new QLabel),
      link_label_(new QLabel),
      aoi_label_(new QLabel),
      recording_label_(new QLabel),
      problem_label_(new QLabel) {
  setWindowTitle(tr("Kestrel inspection"));
  const widgets::VideoView::Clock clock = [link] { return link->Now(); };
  overview_view_->SetClock(clock);
  overview_view_->SetCaption(tr("OVERVIEW: drag to select the object"));
  overview_view_->SetSelectionEnabled(true);
  detail_view_->SetClock(clock);
  detail_view_->SetCaption(tr("DETAIL (stabilized)"));
  // Inside a dark boiler the frames are dim: shown stretched unless the inspector wants them raw.
  overview_view_->SetAutoLevels(true);
  detail_view_->SetAutoLevels(true);
  for (const AoiSizePreset& p : AoiSizePresets()) aoi_size_box_->addItem(tr(p.label));
  aoi_size_box_->setCurrentIndex(kDefaultAoiSize);
  aoi_size_box_->setToolTip(tr("The detail's size on the sensor"));
  problem_label_->setStyleSheet(QStringLiteral("color: #c00000"));
  interleave_label_->setText(tr("no camera status"));

  auto* views = new QSplitter(Qt::Horizontal);
  views->addWidget(overview_view_);
  views->addWidget(detail_view_);
  views->setStretchFactor(0, 1);
  views->setStretchFactor(1, 1);
  auto* controls = new QHBoxLayout;
  controls->addWidget(capture_still_button_);
  controls->addWidget(record_button_);
  controls->addWidget(new QLabel(tr("AOI size:")));
  controls->addWidget(aoi_size_box_);
  controls->addWidget(clear_aoi_button_);
  auto* levels = new QCheckBox(tr("Auto levels"));
  levels->setChecked(true);
  levels->setToolTip(tr("Stretch the brightness for display (recordings are untouched)"));
  connect(levels, &QCheckBox::toggled, this, [this](bool on) {
    overview_view_->SetAutoLevels(on);
    detail_view_->SetAutoLevels(on);
  });
  controls->addWidget(levels);
  controls->addStretch();
  auto* status = new QHBoxLayout;
  for (QLabel* label : {interleave_label_, rates_label_, link_label_, aoi_label_, recording_label_,
                        problem_label_}) {
    status->addWidget(label);
  }
  status->addStretch();
  auto* vertical = new QSplitter(Qt::Vertical);
  vertical->addWidget(views);
  vertical->addWidget(gallery_);
  vertical->setStretchFactor(0, 3);
  vertical->setStretchFactor(1, 1);
  // The video first: the splitter scales these to the window (the gallery's own hint is tall).
  vertical->setSizes({3000, 1000});
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(vertical, 1);
  layout->addLayout(controls);
  layout->addLayout(status);

  connect(link_, &model::LinkClient::overviewChanged, this, [this] {
    if (link_->overview()) overview_view_->SetFrame(*link_->overview());
  });
  connect(link_, &model::LinkClient::detailChanged, this, [this] {
    if (!link_->detail()) return;
    detail_view_->SetFrame(*link_->detail());
    gallery_->onDetailFrame(*link_->detail(), QDateTime::currentDateTime());
  });
  connect(link_, &model::LinkClient::cameraStatusChanged, this, &InspectionWindow::OnCameraStatus);
  connect(link_, &model::LinkClient::cameraCommandAnswered, this,
          &InspectionWindow::OnCameraCommandAnswered);
  connect(overview_view_, &widgets::VideoView::aoiSelected, link_, &model::LinkClient::selectAoi);
  connect(capture_still_button_, &QPushButton::clicked, this,
          [this] { SendCamera(protocol::CameraCommandType::kCaptureStill); });
  connect(clear_aoi_button_, &QPushButton::clicked, this,
          [this] { SendCamera(protocol::CameraCommandType::kClearAoi); });
  connect(record_button_, &QPushButton::clicked, this, &InspectionWindow::ToggleRecording);
  connect(aoi_size_box_, QOverload<int>::of(&QComboBox::activated), this,
          &InspectionWindow::SendAoiSize);
}

QString InspectionWindow::statusText() const {
  QStringList parts;
  for (const QLabel* label : {interleave_label_, rates_label_, link_label_, aoi_label_,
                              recording_label_, problem_label_}) {
    if (!label->text().isEmpty()) parts << label->text();
  }
  return parts.join(QStringLiteral(" | "));
}

void InspectionWindow::SendCamera(protocol::CameraCommandType type) {
  protocol::CameraCommand c;
  c.type = type;
  link_->sendCameraCommand(c);
}

void InspectionWindow::SendAoiSize(int preset_index) {
  if (preset_index < 0 || preset_index >= static_cast<int>(AoiSizePresets().size())) return;
  const AoiSizePreset& p = AoiSizePresets()[static_cast<size_t>(preset_index)];
  protocol::CameraCommand c;
  c.type = protocol::CameraCommandType::kSetAoiSize;
  c.size_px[0] = p.width_px;
  c.size_px[1] = p.height_px;
  link_->sendCameraCommand(c);
}

void InspectionWindow::ToggleRecording() {
  // From the agent's state, not the button's: a lost answer must not invert the meaning.
  SendCamera(recording_ ? protocol::CameraCommandType::kStopRecording
                        : protocol::CameraCommandType::kStartRecording);
}

void InspectionWindow::OnCameraStatus() {
  if (!link_->camera()) return;
  const protocol::CameraStatus& s = *link_->camera();
  overview_view_->SetCameraStatus(s);
  recording_ = s.recording != 0;
  record_button_->setText(recording_ ? tr("Stop recording") : tr("Start recording"));
  const model::CameraStatusText text = model::DescribeCameraStatus(s);
  interleave_label_->setText(text.interleave);
  rates_label_->setText(text.rates);
  link_label_->setText(text.link);
  aoi_label_->setText(text.aoi);
  recording_label_->setText(text.recording);
  problem_label_->setText(text.problem);
}

void InspectionWindow::OnCameraCommandAnswered(int command_type, bool accepted,
                                               const QString& reason) {
  gallery_->onCameraCommandAnswered(command_type, accepted, reason);
  const auto type = static_cast<protocol::CameraCommandType>(command_type);
  if (type == protocol::CameraCommandType::kSelectAoi) {
    overview_view_->AnswerSelection(accepted, reason);
  } else if (!accepted) {
    overview_view_->ShowNotice(
        tr("%1 refused: %2").arg(QString::fromUtf8(protocol::ToString(type)), reason));
  }
}

}  // namespace kestrel::ocu::app
