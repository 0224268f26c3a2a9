#include "ocu/widgets/detail_gallery.h"

#include <QFileDialog>
#include <QHBoxLayout>
#include <QLabel>
#include <QListWidget>
#include <QPixmap>
#include <QPushButton>
#include <QVBoxLayout>

namespace kestrel::ocu::widgets {
namespace {

constexpr int kPreviewMinWidthPx = 320;

QString CaptureTimeText(const protocol::VideoFrame& f) {
  return QStringLiteral("t = %1 s").arg(static_cast<double>(f.capture_time_us) * 1e-6, 0, 'f', 3);
}

QString PositionText(const protocol::VideoFrame& f) {
  if (!f.pose_valid) return QStringLiteral("pose unknown");
  return QStringLiteral("(%1, %2, %3) m")
      .arg(f.camera_position_m[0], 0, 'f', 2)
      .arg(f.camera_position_m[1], 0, 'f', 2)
      .arg(f.camera_position_m[2], 0, 'f', 2);
}

}  // namespace

DetailGallery::DetailGallery(QWidget* parent)
    : QWidget(parent),
      list_(new QListWidget(this)),
      preview_(new QLabel(this)),
      metadata_(new QLabel(this)),
      message_(new QLabel(this)),
      add_current_button_(new QPushButton(tr("Add current detail"), this)),
      save_button_(new QPushButton(tr("Save..."), this)) {
  list_->setViewMode(QListView::IconMode);
  list_->setIconSize(QSize(kThumbnailPx, kThumbnailPx));
  list_->setResizeMode(QListView::Adjust);
  list_->setMovement(QListView::Static);
  list_->setWordWrap(true);
  preview_->setAlignment(Qt::AlignCenter);
  preview_->setMinimumWidth(kPreviewMinWidthPx);
  preview_->setText(tr("no still selected"));
  metadata_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  metadata_->setWordWrap(true);
  save_button_->setEnabled(false);

  auto* buttons = new QHBoxLayout;
  buttons->addWidget(add_current_button_);
  buttons->addWidget(save_button_);
  buttons->addStretch();
  auto* side = new QVBoxLayout;
  side->addWidget(preview_, 1);
  side->addWidget(metadata_);
  side->addLayout(buttons);
  side->addWidget(message_);
  auto* layout = new QHBoxLayout(this);
  layout->addWidget(list_, 1);
  layout->addLayout(side, 1);

  connect(list_, &QListWidget::currentRowChanged, this, &DetailGallery::ShowSelected);
  connect(add_current_button_, &QPushButton::clicked, this, &DetailGallery::addCurrent);
  connect(save_button_, &QPushButton::clicked, this, &DetailGallery::ChooseDirectoryAndSave);
}

DetailGallery::~DetailGallery() = default;

void DetailGallery::onCameraCommandAnswered(int command_type, bool accepted,
                                            const QString& reason) {
  if (command_type != static_cast<int>(protocol::CameraCommandType::kCaptureStill)) return;
  if (accepted) {
    catcher_.Arm();
    SetMessage(tr("still accepted: waiting for the next detail"));
  } else {
    SetMessage(tr("capture still refused: %1").arg(reason));
  }
}

void DetailGallery::onDetailFrame(const protocol::VideoFrame& frame, const QDateTime& received) {
  current_ = Still{frame, QImage(), received};
  if (catcher_.Offer(frame)) addStill(frame, received);
}

void DetailGallery::addCurrent() {
  if (!current_) {
    SetMessage(tr("no detail received yet"));
    return;
  }
  addStill(current_->frame, current_->received);
}

void DetailGallery::addStill(const protocol::VideoFrame& frame, const QDateTime& received) {
  Still still{frame, QImage(), received};
  if (!still.image.loadFromData(frame.data.data(), static_cast<int>(frame.data.size()))) {
    SetMessage(tr("frame %1: cannot decode the image, not added").arg(frame.frame_id));
    return;
  }
  const QPixmap thumbnail = QPixmap::fromImage(still.image.scaled(
      kThumbnailPx, kThumbnailPx, Qt::KeepAspectRatio, Qt::SmoothTransformation));
  auto* item = new QListWidgetItem(QIcon(thumbnail), received.toString(QStringLiteral("HH:mm:ss")) +
                                                         QLatin1Char('\n') + PositionText(frame));
  item->setToolTip(MetadataText(still));
  stills_.push_back(std::move(still));
  list_->addItem(item);
  const int index = count() - 1;
  Select(index);
  SetMessage(tr("still %1 added (frame %2)").arg(index + 1).arg(frame.frame_id));
  Q_EMIT stillAdded(index);
}

void DetailGallery::Select(int index) { list_->setCurrentRow(index); }

int DetailGallery::selectedIndex() const { return list_->currentRow(); }

QString DetailGallery::selectedMetadataText() const {
  return selectedIndex() >= 0 ? metadata_->text() : QString();
}

QString DetailGallery::message() const { return message_->text(); }

void DetailGallery::ShowSelected() {
  const int index = selectedIndex();
  save_button_->setEnabled(index >= 0);
  if (index < 0) {
    preview_->setText(tr("no still selected"));
    metadata_->clear();
    return;
  }
  const Still& s = still(index);
  const QSize box = preview_->size().expandedTo(QSize(kPreviewMinWidthPx, kPreviewMinWidthPx));
  preview_->setPixmap(
      QPixmap::fromImage(s.image.scaled(box, Qt::KeepAspectRatio, Qt::SmoothTransformation)));
  metadata_->setText(MetadataText(s));
}

QString DetailGallery::SaveSelected(const QString& directory, QString* error) {
  const int index = selectedIndex();
  if (index < 0) {
    *error = tr("no still selected");
    return QString();
  }
  const Still& s = still(index);
  return model::SaveStill(s.frame, s.received, directory, error);
}

void DetailGallery::ChooseDirectoryAndSave() {
  const QString directory = QFileDialog::getExistingDirectory(this, tr("Save the still to"));
  if (directory.isEmpty()) return;
  QString error;
  const QString path = SaveSelected(directory, &error);
  SetMessage(path.isEmpty() ? tr("not saved: %1").arg(error) : tr("saved %1").arg(path));
}

void DetailGallery::SetMessage(const QString& text) { message_->setText(text); }

QString DetailGallery::MetadataText(const Still& s) {
  const protocol::VideoFrame& f = s.frame;
  QString text = QStringLiteral("frame %1, %2 (vehicle), received %3\n")
                     .arg(f.frame_id)
                     .arg(CaptureTimeText(f))
                     .arg(s.received.toString(QStringLiteral("yyyy-MM-dd HH:mm:ss.zzz")));
  text += QStringLiteral("camera %1").arg(PositionText(f));
  if (f.pose_valid) {
    text += QStringLiteral(", q = (%1, %2, %3, %4)")
                .arg(f.camera_orientation_wxyz[0], 0, 'f', 4)
                .arg(f.camera_orientation_wxyz[1], 0, 'f', 4)
                .arg(f.camera_orientation_wxyz[2], 0, 'f', 4)
                .arg(f.camera_orientation_wxyz[3], 0, 'f', 4);
  }
  text += QStringLiteral("\n%1 × %2 px, AOI (%3, %4) %5 × %6 on the sensor, %7 µs, %8 dB")
              .arg(f.width_px)
              .arg(f.height_px)
              .arg(f.aoi_px[0])
              .arg(f.aoi_px[1])
              .arg(f.aoi_px[2])
              .arg(f.aoi_px[3])
              .arg(f.exposure_us, 0, 'f', 0)
              .arg(f.gain_db, 0, 'f', 1);
  if (f.object_id != 0) text += QStringLiteral(", object %1").arg(f.object_id);
  return text;
}

}  // namespace kestrel::ocu::widgets
