#pragma once
// The controls of a replay (replay_agent.h): play/pause, the position on a slider with the time,
// the speed and the session's file name. Polls the replay from a timer; the OCU's windows watch it
// through an ordinary LinkClient connected to the replay's port.

#include <QWidget>
#include <functional>
#include <memory>

#include "ocu/model/replay_agent.h"

class QComboBox;
class QLabel;
class QPushButton;
class QSlider;
class QTimer;

namespace kestrel::ocu::widgets {

class ReplayControls : public QWidget {
  Q_OBJECT

 public:
  using Clock = std::function<Time()>;

  // Takes the replay of the session file file_path and polls it every 10 ms on the monotonic
  // clock.
  ReplayControls(std::unique_ptr<model::ReplayAgent> replay, const QString& file_path,
                 QWidget* parent = nullptr);
  ~ReplayControls() override;

  model::ReplayAgent* replay() { return replay_.get(); }
  // Replaces the clock; tests pass a manual one, stop the timer and call Poll() themselves.
  void SetClock(Clock clock) { clock_ = std::move(clock); }
  void SetPollingEnabled(bool enabled);
  // Polls the replay at the clock's time and shows its position.
  void Poll();
  // "position / duration" as shown, e.g. "01:02.5 / 10:00.0".
  QString timeText() const;

 public Q_SLOTS:
  // Plays when paused, pauses when playing.
  void togglePlay();

 private:
  void Refresh();
  void SeekToSlider(int value_ms);

  std::unique_ptr<model::ReplayAgent> replay_;
  Clock clock_;
  QTimer* timer_;
  QPushButton* play_;
  QSlider* position_;
  QLabel* time_;
  QComboBox* speed_;
  QLabel* file_;
  bool refreshing_ = false;  // the slider moves because the replay did, not the operator
};

}  // namespace kestrel::ocu::widgets
