#pragma once
// The inspector's stills: the detail frame that follows an accepted "capture still" (or the current
// detail, on demand), as thumbnails with capture time and camera pose; the selected one large with
// its metadata, and saved as the image received plus a JSON sidecar.

#include <QDateTime>
#include <QImage>
#include <QString>
#include <QWidget>
#include <optional>
#include <vector>

#include "ocu/model/video_model.h"
#include "shared/protocol/messages.h"

class QLabel;
class QListWidget;
class QPushButton;

namespace kestrel::ocu::widgets {

class DetailGallery : public QWidget {
  Q_OBJECT

 public:
  struct Still {
    protocol::VideoFrame frame;
    QImage image;
    QDateTime received;  // on the OCU's wall clock
  };

  static constexpr int kThumbnailPx = 120;

  explicit DetailGallery(QWidget* parent = nullptr);
  ~DetailGallery() override;

  // The stills, oldest first.
  int count() const { return static_cast<int>(stills_.size()); }
  const Still& still(int index) const { return stills_.at(static_cast<size_t>(index)); }
  // True while the gallery waits for the detail an accepted capture asked for.
  bool awaitingStill() const { return catcher_.armed(); }

  // Selects the still at index (shown large with its metadata); -1 selects none.
  void Select(int index);
  // The selected still's index, or -1.
  int selectedIndex() const;
  // The selected still's metadata as shown, empty when none is selected.
  QString selectedMetadataText() const;
  // The last message of the gallery (a refused capture, an undecodable frame, a save's result).
  QString message() const;
  // Writes the selected still into directory (model::SaveStill); returns the image's path, or an
  // empty string with *error set.
  QString SaveSelected(const QString& directory, QString* error);

  QPushButton* addCurrentButton() const { return add_current_button_; }
  QPushButton* saveButton() const { return save_button_; }

  // Returns the metadata text of a still, as the gallery shows it.
  static QString MetadataText(const Still& still);

 public Q_SLOTS:
  // Takes the agent's answer to a camera request: an accepted kCaptureStill arms the catcher.
  void onCameraCommandAnswered(int command_type, bool accepted, const QString& reason);
  // Offers a received detail frame: it becomes the current detail, and the still when one is
  // awaited.
  void onDetailFrame(const kestrel::protocol::VideoFrame& frame, const QDateTime& received);
  // Adds frame as a still and selects it; an undecodable frame is reported and not added.
  void addStill(const kestrel::protocol::VideoFrame& frame, const QDateTime& received);
  // Adds the current detail as a still (nothing when none arrived yet).
  void addCurrent();

 Q_SIGNALS:
  void stillAdded(int index);

 private:
  void ShowSelected();
  void ChooseDirectoryAndSave();
  void SetMessage(const QString& text);

  model::StillCatcher catcher_;
  std::optional<Still> current_;
  std::vector<Still> stills_;
  QListWidget* list_;
  QLabel* preview_;
  QLabel* metadata_;
  QLabel* message_;
  QPushButton* add_current_button_;
  QPushButton* save_button_;
};

}  // namespace kestrel::ocu::widgets
