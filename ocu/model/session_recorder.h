#pragma once
// Records what a LinkClient receives from its agent to a session file (session_file.h), each
// message with the client's time since the recording started. Qt Core only.

#include <QObject>
#include <QString>
#include <cstdint>

#include "ocu/model/link_client.h"
#include "ocu/model/session_file.h"

namespace kestrel::ocu::model {

class SessionRecorder : public QObject {
  Q_OBJECT
  Q_PROPERTY(bool recording READ recording NOTIFY recordingChanged)

 public:
  // Records from client, which must outlive this recorder.
  explicit SessionRecorder(LinkClient* client, QObject* parent = nullptr);
  ~SessionRecorder() override;

  // Starts recording to path (replacing the file): the client's current state first, at time 0,
  // so a replay opens on the picture the operator saw; then every new message. Returns false
  // with *error set when the file cannot be written.
  bool Start(const QString& path, QString* error);
  // Writes what is buffered and closes the file.
  void Stop();

  bool recording() const { return writer_.is_open(); }
  QString path() const { return path_; }
  // The file's size in bytes and its records, so far.
  qint64 bytes() const { return static_cast<qint64>(writer_.bytes()); }
  qint64 records() const { return static_cast<qint64>(writer_.records()); }

 Q_SIGNALS:
  void recordingChanged(bool recording);
  // After a poll that added records.
  void progress(qint64 bytes, qint64 records);
  // Writing failed (disk full, removed medium); the recording has stopped.
  void errorOccurred(const QString& message);

 private:
  void Write(const protocol::Message& message);
  void WriteEvents();
  void WriteMap();
  void WriteParams();
  void ForgetLink();
  void OnPolled();

  LinkClient* const client_;
  SessionWriter writer_;
  QString path_;
  Time start_{0};
  uint64_t records_reported_ = 0;
  uint64_t events_seen_ = 0;
  // The wall cloud is written as a log of its own: its points in arrival order, one file epoch per
  // cloud the link started (a new agent epoch, or a new link).
  uint32_t agent_epoch_ = 0;
  uint64_t map_updates_seen_ = 0;
  uint32_t file_epoch_ = 0;
  uint32_t map_update_id_ = 0;
  size_t map_points_written_ = 0;
};

}  // namespace kestrel::ocu::model
