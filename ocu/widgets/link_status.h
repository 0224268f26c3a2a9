#pragma once
// The status bar's view of the link: its state in colour (LOST in red, a regained link announced
// for a few seconds), RTT, loss, bandwidth, and whether this OCU holds the control lease.

#include <QElapsedTimer>
#include <QLabel>
#include <QTimer>
#include <QWidget>

#include "ocu/model/link_client.h"

namespace kestrel::ocu::widgets {

class LinkStatus : public QWidget {
  Q_OBJECT

 public:
  // How long "REGAINED" stays up after a lost link comes back.
  static constexpr int kRegainedShownMs = 4000;

  // Shows link's status and follows its changes; link must outlive this widget.
  explicit LinkStatus(model::LinkClient* link, QWidget* parent = nullptr);

  // The text of the state indicator ("LINK UP", "LINK LOST", ...), for tests.
  QString stateText() const { return state_->text(); }
  // The text of the control indicator, for tests.
  QString controlText() const { return control_->text(); }

 private:
  void RefreshState();
  void RefreshNumbers();
  void RefreshControl();

  model::LinkClient* const link_;
  QLabel* state_;
  QLabel* rtt_;
  QLabel* loss_;
  QLabel* bandwidth_;
  QLabel* control_;
  QTimer regained_timer_;
  QTimer lost_ticker_;  // refreshes the time since the link was lost
  QElapsedTimer lost_since_;
};

}  // namespace kestrel::ocu::widgets
