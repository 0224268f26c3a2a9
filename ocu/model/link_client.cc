#include "ocu/model/link_client.h"

#include <cmath>
#include <utility>

namespace kestrel::ocu::model {
namespace {

constexpr int kPollPeriodMs = 10;

const std::optional<protocol::Telemetry> kNoTelemetry;
const std::optional<protocol::LaserScan> kNoScan;
const std::optional<protocol::LocalizationStatus> kNoLocalization;

LinkClient::State FromProtocol(protocol::LinkState s) {
  switch (s) {
    case protocol::LinkState::kConnecting:
      return LinkClient::State::Connecting;
    case protocol::LinkState::kUp:
      return LinkClient::State::Up;
    case protocol::LinkState::kDegraded:
      return LinkClient::State::Degraded;
    case protocol::LinkState::kLost:
      return LinkClient::State::Lost;
  }
  return LinkClient::State::Lost;
}

// Emits notify when value changed by more than a display-irrelevant epsilon.
template <class Notify>
void SetIfChanged(double* member, double value, Notify notify) {
  if (std::abs(*member - value) < 1e-9) return;
  *member = value;
  notify(value);
}

}  // namespace

LinkClient::LinkClient(QObject* parent)
    : QObject(parent), start_(std::chrono::steady_clock::now()) {
  // Q_ENUM declares the type; queued connections and QSignalSpy also need it registered by name.
  qRegisterMetaType<LinkClient::State>("kestrel::ocu::model::LinkClient::State");
  clock_ = [this] {
    return std::chrono::duration_cast<Time>(std::chrono::steady_clock::now() - start_);
  };
  poll_timer_.setTimerType(Qt::PreciseTimer);
  poll_timer_.setInterval(kPollPeriodMs);
  connect(&poll_timer_, &QTimer::timeout, this, [this] { Poll(Now()); });
}

LinkClient::~LinkClient() = default;

bool LinkClient::Connect(const VehicleLinkOptions& options, const protocol::Key& key,
                         QString* error) {
  Disconnect();
  // VehicleLink adds its agent at Time{0}: the clock restarts so that both agree.
  start_ = std::chrono::steady_clock::now();
  auto link = std::make_unique<VehicleLink>(
      options, key, [](const std::string& line) { qInfo("%s", line.c_str()); });
  if (!link->ok()) {
    if (error) *error = QString::fromStdString(link->error());
    return false;
  }
  link_ = std::move(link);
  readable_ = std::make_unique<QSocketNotifier>(link_->socket_fd(), QSocketNotifier::Read);
  connect(readable_.get(), &QSocketNotifier::activated, this, [this] { Poll(Now()); });
  auto_take_control_sent_ = false;
  events_seen_ = 0;
  poll_timer_.start();
  Q_EMIT connectedChanged();
  UpdateProperties();
  return true;
}

void LinkClient::Disconnect() {
  if (!link_) return;
  poll_timer_.stop();
  readable_.reset();
  link_.reset();
  Q_EMIT connectedChanged();
  UpdateProperties();
}

void LinkClient::SetPollingEnabled(bool enabled) {
  if (enabled && link_) {
    poll_timer_.start();
  } else {
    poll_timer_.stop();
  }
  if (readable_) readable_->setEnabled(enabled && link_);
}

Time LinkClient::Now() const { return clock_(); }

void LinkClient::Poll(Time now) {
  if (!link_) return;
  const PollChanges changes = link_->Poll(now);
  UpdateProperties();
  if (changes.telemetry) Q_EMIT telemetryChanged();
  if (changes.scan) Q_EMIT scanChanged();
  if (changes.localization) Q_EMIT localizationChanged();
  if (changes.collision) Q_EMIT collisionChanged();
  if (changes.overview) Q_EMIT overviewChanged();
  if (changes.detail) Q_EMIT detailChanged();
  if (changes.camera) Q_EMIT cameraStatusChanged();
  if (changes.params) Q_EMIT paramsChanged();
  if (changes.map_cloud) Q_EMIT mapCloudChanged();
  if (changes.wall_lines) Q_EMIT wallLinesChanged();
  if (changes.events) {
    for (const protocol::Event& e : link_->EventsSince(&events_seen_)) {
      Q_EMIT eventReceived(static_cast<int>(e.severity), QString::fromStdString(e.text));
    }
  }
  if (auto_take_control_ && !auto_take_control_sent_ && state_ == State::Up) {
    auto_take_control_sent_ = true;
    if (!has_control_) takeControl();
  }
  Q_EMIT polled(static_cast<qint64>(now.count()));
}

void LinkClient::UpdateProperties() {
  const State previous = state_;
  const State next = link_ ? FromProtocol(link_->state()) : State::Disconnected;
  if (next != previous) {
    state_ = next;
    Q_EMIT linkStateChanged(next);
    if (next == State::Lost) Q_EMIT linkLost();
    if (previous == State::Lost && (next == State::Up || next == State::Degraded))
      Q_EMIT linkRegained();
  }
  double rx = 0, tx = 0, rtt = 0, loss = 0;
  bool control = false;
  if (link_) {
    const protocol::PeerStatus& s = link_->status();
    rx = TotalBytesPerSecond(s.rx_bytes_per_s);
    tx = TotalBytesPerSecond(s.tx_bytes_per_s);
    rtt = s.rtt_ms;
    loss = s.loss_percent;
    // A lease heard over a lost link is stale: the agent has most likely revoked it.
    control = link_->has_control() && state_ != State::Lost;
  }
  SetIfChanged(&rtt_ms_, rtt, [this](double v) { Q_EMIT rttMsChanged(v); });
  SetIfChanged(&loss_percent_, loss, [this](double v) { Q_EMIT lossPercentChanged(v); });
  SetIfChanged(&rx_bytes_per_s_, rx, [this](double v) { Q_EMIT rxBytesPerSecondChanged(v); });
  SetIfChanged(&tx_bytes_per_s_, tx, [this](double v) { Q_EMIT txBytesPerSecondChanged(v); });
  if (control != has_control_) {
    has_control_ = control;
    Q_EMIT hasControlChanged(control);
  }
}

QString LinkClient::StateText(State state) {
  switch (state) {
    case State::Disconnected:
      return QStringLiteral("DISCONNECTED");
    case State::Connecting:
      return QStringLiteral("CONNECTING");
    case State::Up:
      return QStringLiteral("UP");
    case State::Degraded:
      return QStringLiteral("DEGRADED");
    case State::Lost:
      return QStringLiteral("LOST");
  }
  return QStringLiteral("UNKNOWN");
}

QString LinkClient::linkStateText() const { return StateText(state_); }

QString LinkClient::agentAddress() const {
  return link_ ? QString::fromStdString(link_->agent().ToString()) : QString();
}

const std::optional<protocol::Telemetry>& LinkClient::telemetry() const {
  return link_ ? link_->telemetry() : kNoTelemetry;
}

const std::optional<protocol::LaserScan>& LinkClient::scan() const {
  return link_ ? link_->scan() : kNoScan;
}

const std::optional<protocol::LocalizationStatus>& LinkClient::localization() const {
  return link_ ? link_->localization() : kNoLocalization;
}

const std::optional<protocol::CollisionStatus>& LinkClient::collision() const {
  static const std::optional<protocol::CollisionStatus> kNone;
  return link_ ? link_->collision() : kNone;
}

const std::optional<protocol::VideoFrame>& LinkClient::overview() const {
  static const std::optional<protocol::VideoFrame> kNone;
  return link_ ? link_->overview() : kNone;
}

const std::optional<protocol::VideoFrame>& LinkClient::detail() const {
  static const std::optional<protocol::VideoFrame> kNone;
  return link_ ? link_->detail() : kNone;
}

const std::optional<protocol::CameraStatus>& LinkClient::camera() const {
  static const std::optional<protocol::CameraStatus> kNone;
  return link_ ? link_->camera() : kNone;
}

const std::map<std::string, protocol::ParamInfo>& LinkClient::params() const {
  static const std::map<std::string, protocol::ParamInfo> kNone;
  return link_ ? link_->params() : kNone;
}

namespace {

// Why a request was not accepted, for the operator.
QString RejectionText(protocol::RequestOutcome outcome, const protocol::CommandAck* ack) {
  if (outcome == protocol::RequestOutcome::kTimedOut)
    return QStringLiteral("no answer from the agent");
  if (!ack) return QStringLiteral("unexpected answer from the agent");
  return QString::fromUtf8(protocol::ToString(ack->result)) + QStringLiteral(": ") +
         QString::fromStdString(ack->reason);
}

}  // namespace

void LinkClient::sendCameraCommand(const protocol::CameraCommand& command) {
  if (!link_) {
    Q_EMIT cameraCommandAnswered(static_cast<int>(command.type), false,
                                 QStringLiteral("not connected"));
    return;
  }
  const int type = static_cast<int>(command.type);
  link_->SendCameraCommand(
      command, Now(),
      [this, type](protocol::RequestOutcome outcome, const protocol::CommandAck* ack) {
        if (outcome == protocol::RequestOutcome::kSuperseded) return;
        const bool accepted = ack && ack->result == protocol::AckResult::kAccepted;
        Q_EMIT cameraCommandAnswered(type, accepted,
                                     accepted ? QString() : RejectionText(outcome, ack));
      });
}

void LinkClient::selectAoi(const QRectF& r) {
  protocol::CameraCommand c;
  c.type = protocol::CameraCommandType::kSelectAoi;
  c.rect_px[0] = static_cast<float>(r.left());
  c.rect_px[1] = static_cast<float>(r.top());
  c.rect_px[2] = static_cast<float>(r.right());
  c.rect_px[3] = static_cast<float>(r.bottom());
  sendCameraCommand(c);
}

void LinkClient::requestParams() {
  if (link_) link_->RequestParams(Now());
}

void LinkClient::setParam(const QString& name, double value) {
  if (!link_) {
    Q_EMIT paramAnswered(name, value, false, QStringLiteral("not connected"));
    return;
  }
  link_->SetParam(
      name.toStdString(), value, Now(),
      [this, name, value](protocol::RequestOutcome outcome, const protocol::CommandAck* ack) {
        if (outcome == protocol::RequestOutcome::kSuperseded) return;
        const bool accepted = ack && ack->result == protocol::AckResult::kAccepted;
        Q_EMIT paramAnswered(name, value, accepted,
                             accepted ? QString() : RejectionText(outcome, ack));
      });
}

VehicleLink::AckFn LinkClient::AckHandler(protocol::CommandType type) {
  return [this, type](protocol::RequestOutcome outcome, const protocol::CommandAck* ack) {
    const QString name = QString::fromUtf8(protocol::ToString(type));
    if (outcome == protocol::RequestOutcome::kSuperseded) return;  // a newer setpoint replaced it
    if (outcome == protocol::RequestOutcome::kTimedOut) {
      Q_EMIT commandRejected(name, QStringLiteral("no answer from the agent"));
      return;
    }
    if (!ack) {
      Q_EMIT commandRejected(name, QStringLiteral("unexpected answer from the agent"));
    } else if (ack->result != protocol::AckResult::kAccepted) {
      Q_EMIT commandRejected(name, QString::fromUtf8(protocol::ToString(ack->result)) +
                                       QStringLiteral(": ") + QString::fromStdString(ack->reason));
    }
  };
}

void LinkClient::Send(protocol::CommandType type) {
  if (!link_) return;
  protocol::Command c;
  c.type = type;
  link_->SendCommand(c, Now(), AckHandler(type));
}

void LinkClient::takeControl() { Send(protocol::CommandType::kTakeControl); }
void LinkClient::releaseControl() { Send(protocol::CommandType::kReleaseControl); }
void LinkClient::hold() { Send(protocol::CommandType::kHold); }
void LinkClient::takeoff() { Send(protocol::CommandType::kTakeoff); }
void LinkClient::land() { Send(protocol::CommandType::kLand); }

void LinkClient::sendVelocity(double forward_mps, double left_mps, double up_mps,
                              double yaw_rate_radps) {
  if (!link_) return;
  link_->SendVelocity(static_cast<float>(forward_mps), static_cast<float>(left_mps),
                      static_cast<float>(up_mps), static_cast<float>(yaw_rate_radps), Now(),
                      AckHandler(protocol::CommandType::kVelocity));
}

void LinkClient::sendVirtualPoint(double x_m, double y_m, double z_m, double yaw_rad) {
  if (!link_) return;
  protocol::Command c;
  c.type = protocol::CommandType::kVirtualPoint;
  c.position_m[0] = static_cast<float>(x_m);
  c.position_m[1] = static_cast<float>(y_m);
  c.position_m[2] = static_cast<float>(z_m);
  c.yaw_rad = static_cast<float>(yaw_rad);
  link_->SendCommand(c, Now(), AckHandler(c.type));
}

}  // namespace kestrel::ocu::model
