#include "ocu/model/session_recorder.h"

#include <QDateTime>
#include <algorithm>

namespace kestrel::ocu::model {

SessionRecorder::SessionRecorder(LinkClient* client, QObject* parent)
    : QObject(parent), client_(client) {
  // Each signal names one kind; the accessor holds the message that raised it.
  auto write_latest = [this](const auto& latest) {
    if (latest) Write(*latest);
  };
  connect(client_, &LinkClient::telemetryChanged, this,
          [this, write_latest] { write_latest(client_->telemetry()); });
  connect(client_, &LinkClient::scanChanged, this,
          [this, write_latest] { write_latest(client_->scan()); });
  connect(client_, &LinkClient::localizationChanged, this,
          [this, write_latest] { write_latest(client_->localization()); });
  connect(client_, &LinkClient::collisionChanged, this,
          [this, write_latest] { write_latest(client_->collision()); });
  connect(client_, &LinkClient::overviewChanged, this,
          [this, write_latest] { write_latest(client_->overview()); });
  connect(client_, &LinkClient::detailChanged, this,
          [this, write_latest] { write_latest(client_->detail()); });
  connect(client_, &LinkClient::cameraStatusChanged, this,
          [this, write_latest] { write_latest(client_->camera()); });
  connect(client_, &LinkClient::paramsChanged, this, &SessionRecorder::WriteParams);
  connect(client_, &LinkClient::eventReceived, this, &SessionRecorder::WriteEvents);
  connect(client_, &LinkClient::polled, this, &SessionRecorder::OnPolled);
  connect(client_, &LinkClient::connectedChanged, this, &SessionRecorder::ForgetLink);
}

SessionRecorder::~SessionRecorder() { writer_.Close(); }

bool SessionRecorder::Start(const QString& path, QString* error) {
  Stop();
  SessionHeader header;
  header.start_wall_time_us = static_cast<uint64_t>(QDateTime::currentMSecsSinceEpoch()) * 1000;
  header.agent_address = client_->agentAddress().toStdString();
  if (!writer_.Open(path.toStdString(), header)) {
    if (error) *error = QString::fromStdString(writer_.error());
    return false;
  }
  path_ = path;
  start_ = client_->Now();
  records_reported_ = 0;
  file_epoch_ = 0;
  ForgetLink();
  if (const VehicleLink* link = client_->link()) events_seen_ = link->events_received();
  Q_EMIT recordingChanged(true);
  if (client_->telemetry()) Write(*client_->telemetry());
  if (client_->scan()) Write(*client_->scan());
  if (client_->localization()) Write(*client_->localization());
  if (client_->collision()) Write(*client_->collision());
  if (client_->camera()) Write(*client_->camera());
  if (client_->overview()) Write(*client_->overview());
  if (client_->detail()) Write(*client_->detail());
  if (!client_->params().empty()) WriteParams();
  WriteMap();
  if (recording()) return true;
  if (error) *error = QString::fromStdString(writer_.error());  // errorOccurred said it too
  return false;
}

void SessionRecorder::Stop() {
  if (!recording()) return;
  const bool closed = writer_.Close();
  Q_EMIT progress(bytes(), records());
  Q_EMIT recordingChanged(false);
  if (!closed) Q_EMIT errorOccurred(QString::fromStdString(writer_.error()));
}

void SessionRecorder::Write(const protocol::Message& message) {
  if (!recording()) return;
  if (writer_.Append(client_->Now() - start_, message)) return;
  Q_EMIT recordingChanged(false);
  Q_EMIT errorOccurred(QStringLiteral("Recording stopped: ") +
                       QString::fromStdString(writer_.error()));
}

void SessionRecorder::WriteEvents() {
  const VehicleLink* link = client_->link();
  if (!recording() || !link) return;
  for (const protocol::Event& e : link->EventsSince(&events_seen_)) Write(e);
}

void SessionRecorder::WriteParams() {
  protocol::ParamList list;
  for (const auto& [name, info] : client_->params()) list.params.push_back(info);
  Write(list);
}

void SessionRecorder::WriteMap() {
  const VehicleLink* link = client_->link();
  if (!recording() || !link) return;
  const MapCloud& cloud = link->map_cloud();
  if (cloud.epoch == 0 || cloud.updates == map_updates_seen_) return;
  if (cloud.epoch != agent_epoch_ || cloud.points.size() < map_points_written_) {
    agent_epoch_ = cloud.epoch;
    ++file_epoch_;
    map_update_id_ = 0;
    map_points_written_ = 0;
  }
  map_updates_seen_ = cloud.updates;
  protocol::MapUpdate update;
  update.time_us = link->wall_lines_time_us();
  update.epoch = file_epoch_;
  update.update_id = ++map_update_id_;
  update.first_index = static_cast<uint32_t>(map_points_written_);
  update.points.assign(cloud.points.begin() + static_cast<std::ptrdiff_t>(map_points_written_),
                       cloud.points.end());
  update.cloud_points =
      std::max<uint32_t>(cloud.agent_points, static_cast<uint32_t>(cloud.points.size()));
  update.walls = link->wall_lines();
  map_points_written_ = cloud.points.size();
  Write(update);
}

void SessionRecorder::ForgetLink() {
  events_seen_ = 0;
  agent_epoch_ = 0;
  map_updates_seen_ = 0;
}

void SessionRecorder::OnPolled() {
  WriteMap();
  if (!recording()) return;
  if (!writer_.FlushIfDue(client_->Now() - start_)) {
    Q_EMIT recordingChanged(false);
    Q_EMIT errorOccurred(QStringLiteral("Recording stopped: ") +
                         QString::fromStdString(writer_.error()));
    return;
  }
  if (writer_.records() != records_reported_) {
    records_reported_ = writer_.records();
    Q_EMIT progress(bytes(), records());
  }
}

}  // namespace kestrel::ocu::model
