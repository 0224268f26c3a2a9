#include "ocu/widgets/link_status.h"

#include <QFontDatabase>
#include <QHBoxLayout>

namespace kestrel::ocu::widgets {
namespace {

using State = model::LinkClient::State;

QString Badge(const char* background) {
  return QStringLiteral(
             "QLabel { color: white; background: %1; font-weight: bold; padding: 1px 8px; "
             "border-radius: 3px; }")
      .arg(QLatin1String(background));
}

QString Rate(double bytes_per_s) {
  return bytes_per_s >= 1e6 ? QStringLiteral("%1 MB/s").arg(bytes_per_s / 1e6, 0, 'f', 2)
                            : QStringLiteral("%1 kB/s").arg(bytes_per_s / 1e3, 0, 'f', 1);
}

}  // namespace

LinkStatus::LinkStatus(model::LinkClient* link, QWidget* parent) : QWidget(parent), link_(link) {
  state_ = new QLabel(this);
  state_->setMinimumWidth(220);  // wide and steady: the first thing the operator's eye looks for
  state_->setAlignment(Qt::AlignCenter);
  rtt_ = new QLabel(this);
  loss_ = new QLabel(this);
  bandwidth_ = new QLabel(this);
  control_ = new QLabel(this);
  const QFont fixed = QFontDatabase::systemFont(QFontDatabase::FixedFont);
  for (QLabel* l : {rtt_, loss_, bandwidth_}) l->setFont(fixed);
  auto* layout = new QHBoxLayout(this);
  layout->setContentsMargins(4, 0, 4, 0);
  layout->addWidget(state_);
  layout->addWidget(rtt_);
  layout->addWidget(loss_);
  layout->addWidget(bandwidth_);
  layout->addWidget(control_);
  layout->addStretch(1);

  regained_timer_.setSingleShot(true);
  regained_timer_.setInterval(kRegainedShownMs);
  connect(&regained_timer_, &QTimer::timeout, this, &LinkStatus::RefreshState);
  connect(link_, &model::LinkClient::linkRegained, this, [this] {
    regained_timer_.start();
    RefreshState();
  });
  lost_ticker_.setInterval(1000);
  connect(&lost_ticker_, &QTimer::timeout, this, &LinkStatus::RefreshState);
  connect(link_, &model::LinkClient::linkLost, this, [this] {
    lost_since_.start();
    lost_ticker_.start();
    RefreshState();
  });
  connect(link_, &model::LinkClient::linkStateChanged, this, &LinkStatus::RefreshState);
  connect(link_, &model::LinkClient::linkStateChanged, this, &LinkStatus::RefreshNumbers);
  connect(link_, &model::LinkClient::connectedChanged, this, &LinkStatus::RefreshState);
  for (auto signal :
       {&model::LinkClient::rttMsChanged, &model::LinkClient::lossPercentChanged,
        &model::LinkClient::rxBytesPerSecondChanged, &model::LinkClient::txBytesPerSecondChanged}) {
    connect(link_, signal, this, &LinkStatus::RefreshNumbers);
  }
  connect(link_, &model::LinkClient::hasControlChanged, this, &LinkStatus::RefreshControl);
  RefreshState();
  RefreshNumbers();
  RefreshControl();
}

void LinkStatus::RefreshState() {
  const State s = link_->linkState();
  if (s == State::Lost) regained_timer_.stop();
  if (s != State::Lost) lost_ticker_.stop();
  const bool regained = regained_timer_.isActive() && (s == State::Up || s == State::Degraded);
  QString text = QStringLiteral("LINK ") + model::LinkClient::StateText(s);
  if (regained) text += QStringLiteral(" (REGAINED)");
  if (s == State::Lost && lost_since_.isValid()) {
    text += QStringLiteral(" for %1 s").arg(lost_since_.elapsed() / 1000);  // since declared LOST
  }
  state_->setText(text);
  switch (s) {
    case State::Disconnected:
      state_->setStyleSheet(Badge("#616161"));
      break;
    case State::Connecting:
      state_->setStyleSheet(Badge("#1565c0"));
      break;
    case State::Up:
      state_->setStyleSheet(Badge(regained ? "#00897b" : "#2e7d32"));
      break;
    case State::Degraded:
      state_->setStyleSheet(Badge("#ef6c00"));
      break;
    case State::Lost:
      state_->setStyleSheet(Badge("#d50000"));
      break;
  }
  state_->setToolTip(link_->agentAddress());
  RefreshControl();
}

void LinkStatus::RefreshNumbers() {
  // Over a lost or absent link the last figures would look live: show none.
  if (link_->linkState() == State::Lost || link_->linkState() == State::Disconnected) {
    rtt_->setText(QStringLiteral("RTT    -- ms"));
    loss_->setText(QStringLiteral("loss    -- %"));
    bandwidth_->setText(QStringLiteral("rx -- kB/s  tx -- kB/s"));
    return;
  }
  rtt_->setText(QStringLiteral("RTT %1 ms").arg(link_->rttMs(), 5, 'f', 1));
  loss_->setText(QStringLiteral("loss %1 %").arg(link_->lossPercent(), 5, 'f', 1));
  bandwidth_->setText(QStringLiteral("rx %1  tx %2")
                          .arg(Rate(link_->rxBytesPerSecond()), Rate(link_->txBytesPerSecond())));
}

void LinkStatus::RefreshControl() {
  if (link_->hasControl()) {
    control_->setText(QStringLiteral("IN CONTROL"));
    control_->setStyleSheet(Badge("#2e7d32"));
  } else {
    control_->setText(QStringLiteral("NO CONTROL"));
    control_->setStyleSheet(Badge("#616161"));
  }
}

}  // namespace kestrel::ocu::widgets
