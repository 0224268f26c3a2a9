#pragma once
// The Qt face of the link for the widgets: wraps a VehicleLink, polls it from a timer on the
// monotonic clock and republishes its state as properties with change signals. Links Qt Core only.

#include <QObject>
#include <QRectF>
#include <QSocketNotifier>
#include <QString>
#include <QTimer>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>

#include "ocu/model/vehicle_link.h"

namespace kestrel::ocu::model {

class LinkClient : public QObject {
  Q_OBJECT
  Q_PROPERTY(State linkState READ linkState NOTIFY linkStateChanged)
  Q_PROPERTY(QString linkStateText READ linkStateText NOTIFY linkStateChanged)
  Q_PROPERTY(double rttMs READ rttMs NOTIFY rttMsChanged)
  Q_PROPERTY(double lossPercent READ lossPercent NOTIFY lossPercentChanged)
  Q_PROPERTY(double rxBytesPerSecond READ rxBytesPerSecond NOTIFY rxBytesPerSecondChanged)
  Q_PROPERTY(double txBytesPerSecond READ txBytesPerSecond NOTIFY txBytesPerSecondChanged)
  Q_PROPERTY(bool hasControl READ hasControl NOTIFY hasControlChanged)
  Q_PROPERTY(QString agentAddress READ agentAddress NOTIFY connectedChanged)

 public:
  // The link protocol's states, plus Disconnected before Connect().
  enum class State { Disconnected, Connecting, Up, Degraded, Lost };
  Q_ENUM(State)

  // Returns the time to poll at.
  using Clock = std::function<Time()>;

  // Creates a client that is not yet connected; the clock defaults to the monotonic clock.
  explicit LinkClient(QObject* parent = nullptr);
  ~LinkClient() override;

  // Opens a link to the agent in options (replacing any previous one) and starts polling;
  // returns false with *error set when the socket cannot be bound.
  bool Connect(const VehicleLinkOptions& options, const protocol::Key& key, QString* error);

  // Closes the link; the state becomes Disconnected.
  void Disconnect();

  // Replaces the clock; tests pass a manual one and call Poll() themselves.
  void SetClock(Clock clock) { clock_ = std::move(clock); }

  // Starts or stops the 10 ms poll timer (on after Connect).
  void SetPollingEnabled(bool enabled);

  // Sends TakeControl automatically the first time the link comes UP after Connect().
  void SetAutoTakeControl(bool enabled) { auto_take_control_ = enabled; }

  // Polls the link at now and emits a signal for everything that changed.
  void Poll(Time now);

  // The current time on this client's clock (zero at Connect()).
  Time Now() const;

  // The wrapped link, or nullptr before Connect().
  VehicleLink* link() { return link_.get(); }
  const VehicleLink* link() const { return link_.get(); }

  // The link's state as this OCU sees it, and its display text.
  State linkState() const { return state_; }
  QString linkStateText() const;
  // Smoothed round-trip time in milliseconds; 0 until measured.
  double rttMs() const { return rtt_ms_; }
  // Datagrams from the agent lost over the last second, in percent.
  double lossPercent() const { return loss_percent_; }
  // Bytes per second received from and sent to the agent, all channels, over the last second.
  double rxBytesPerSecond() const { return rx_bytes_per_s_; }
  double txBytesPerSecond() const { return tx_bytes_per_s_; }
  // True when the agent's heartbeats say this OCU holds the control lease (false while LOST).
  bool hasControl() const { return has_control_; }
  // The agent's "a.b.c.d:port", empty before Connect().
  QString agentAddress() const;

  // The latest telemetry and scan, if any arrived.
  const std::optional<protocol::Telemetry>& telemetry() const;
  const std::optional<protocol::LaserScan>& scan() const;
  // The latest localization status, if any arrived.
  const std::optional<protocol::LocalizationStatus>& localization() const;
  // The latest collision guard status (sectors, TTC, alarm levels), if any arrived.
  const std::optional<protocol::CollisionStatus>& collision() const;
  // The latest overview and detail frames and camera status, if any arrived.
  const std::optional<protocol::VideoFrame>& overview() const;
  const std::optional<protocol::VideoFrame>& detail() const;
  const std::optional<protocol::CameraStatus>& camera() const;
  // The agent's parameters, as last listed (RequestParams / after a ParamSet).
  const std::map<std::string, protocol::ParamInfo>& params() const;

  // Returns the display text of a state ("UP", "LOST", ...).
  static QString StateText(State state);

 public Q_SLOTS:
  // Asks the agent for the control lease.
  void takeControl();
  // Hands the control lease back.
  void releaseControl();
  // Sends a body-frame velocity setpoint (forward, left, up in m/s; yaw rate counter-clockwise).
  void sendVelocity(double forward_mps, double left_mps, double up_mps, double yaw_rate_radps);
  // Sends a virtual point for the vehicle to follow (world frame, m; heading counter-clockwise
  // from world x).
  void sendVirtualPoint(double x_m, double y_m, double z_m, double yaw_rad);
  // Commands the vehicle to hold its position.
  void hold();
  // Commands a takeoff.
  void takeoff();
  // Commands a landing.
  void land();
  // Sends a camera request; the answer comes as cameraCommandAnswered.
  void sendCameraCommand(const kestrel::protocol::CameraCommand& command);
  // Asks the agent to track the object inside the rectangle (overview pixels).
  void selectAoi(const QRectF& overview_px);
  // Asks for every parameter (the answer: paramsChanged).
  void requestParams();
  // Sets one parameter; the answer comes as paramAnswered.
  void setParam(const QString& name, double value);

 Q_SIGNALS:
  void linkStateChanged(kestrel::ocu::model::LinkClient::State state);
  void rttMsChanged(double rtt_ms);
  void lossPercentChanged(double loss_percent);
  void rxBytesPerSecondChanged(double bytes_per_s);
  void txBytesPerSecondChanged(double bytes_per_s);
  void hasControlChanged(bool has_control);
  void connectedChanged();
  void telemetryChanged();
  void scanChanged();
  void localizationChanged();
  void collisionChanged();
  void overviewChanged();
  void detailChanged();
  void cameraStatusChanged();
  void paramsChanged();
  // Wall cloud points added, or the cloud started over (link()->map_cloud()).
  void mapCloudChanged();
  // The latest scan's wall lines (link()->wall_lines()).
  void wallLinesChanged();
  // The agent's answer to a camera request: accepted, or refused/failed with the reason.
  void cameraCommandAnswered(int command_type, bool accepted, const QString& reason);
  // The agent's answer to a ParamSet.
  void paramAnswered(const QString& name, double value, bool accepted, const QString& reason);
  // An event from the agent; severity is a protocol::Severity value.
  void eventReceived(int severity, const QString& text);
  void linkLost();
  void linkRegained();
  // A command ended without being accepted: refused, failed or timed out (reason says which).
  void commandRejected(const QString& command, const QString& reason);
  // After every Poll, with the poll's time in nanoseconds on this client's clock.
  void polled(qint64 now_ns);

 private:
  void Send(protocol::CommandType type);
  VehicleLink::AckFn AckHandler(protocol::CommandType type);
  void UpdateProperties();

  Clock clock_;
  std::chrono::steady_clock::time_point start_;
  std::unique_ptr<VehicleLink> link_;
  QTimer poll_timer_;                          // the link's timers: heartbeats, retries, states
  std::unique_ptr<QSocketNotifier> readable_;  // datagrams are handled as they arrive
  bool auto_take_control_ = false;
  bool auto_take_control_sent_ = false;
  uint64_t events_seen_ = 0;

  State state_ = State::Disconnected;
  double rtt_ms_ = 0;
  double loss_percent_ = 0;
  double rx_bytes_per_s_ = 0;
  double tx_bytes_per_s_ = 0;
  bool has_control_ = false;
};

}  // namespace kestrel::ocu::model
