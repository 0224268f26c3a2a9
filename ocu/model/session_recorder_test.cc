#include "ocu/model/session_recorder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <QCoreApplication>
#include <QSignalSpy>
#include <filesystem>

#include "ocu/testing/fake_agent.h"

namespace kestrel::ocu::model {
namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("kestrel_recorder_" + std::to_string(::getpid()) + "_" + name + ".ksession"))
      .string();
}

// A fake agent and a LinkClient stepped together on a manual clock, the client recorded.
class SessionRecorderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    key_ = protocol::GenerateKey();
    agent_ = std::make_unique<testing::FakeAgent>(testing::FakeAgentOptions(), key_);
    ASSERT_TRUE(agent_->ok());
    client_.SetClock([this] { return now_; });
    VehicleLinkOptions options;
    options.agent = *protocol::PeerAddress::Parse("127.0.0.1", agent_->port());
    QString error;
    ASSERT_TRUE(client_.Connect(options, key_, &error)) << error.toStdString();
    client_.SetPollingEnabled(false);
  }

  void Run(Duration duration) {
    for (const Time end = now_ + duration; now_ < end;) {
      now_ += milliseconds(10);
      agent_->Poll(now_);
      client_.Poll(now_);
    }
  }

  protocol::Key key_;
  Time now_{0};
  std::unique_ptr<testing::FakeAgent> agent_;
  LinkClient client_;
  SessionRecorder recorder_{&client_};
};

TEST_F(SessionRecorderTest, RecordsEveryMessageAtItsReceiveTime) {
  const std::string path = TempPath("fake_agent");
  Run(Seconds(1));
  ASSERT_EQ(client_.linkState(), LinkClient::State::Up);
  QSignalSpy recording(&recorder_, &SessionRecorder::recordingChanged);
  QSignalSpy progress(&recorder_, &SessionRecorder::progress);
  std::vector<uint64_t> telemetry_received;
  QObject::connect(&client_, &LinkClient::telemetryChanged, &client_,
                   [&] { telemetry_received.push_back(client_.telemetry()->time_us); });
  const uint64_t snapshot_time_us = client_.telemetry()->time_us;
  const uint32_t snapshot_scan = client_.scan()->scan_id;
  const Time start = now_;
  QString error;
  ASSERT_TRUE(recorder_.Start(QString::fromStdString(path), &error)) << error.toStdString();
  EXPECT_TRUE(recorder_.recording());
  EXPECT_EQ(recorder_.records(), 2);  // the telemetry and scan the windows show
  Run(Seconds(1));
  protocol::LocalizationStatus localization;
  localization.state = protocol::LocalizationState::kDegraded;
  localization.reason = "few walls";
  agent_->SendLocalization(localization, now_);
  agent_->SendEvent(protocol::Severity::kWarning, "wall close ahead", now_);
  Run(Seconds(1));
  recorder_.Stop();
  EXPECT_FALSE(recorder_.recording());
  ASSERT_EQ(recording.count(), 2);
  EXPECT_TRUE(recording.at(0).at(0).toBool());
  EXPECT_FALSE(recording.at(1).at(0).toBool());
  ASSERT_GT(progress.count(), 10);
  EXPECT_EQ(progress.last().at(1).toLongLong(), recorder_.records());
  EXPECT_EQ(static_cast<uint64_t>(recorder_.bytes()), std::filesystem::file_size(path));

  SessionReader reader;
  ASSERT_TRUE(reader.Open(path)) << reader.error();
  EXPECT_EQ(reader.problem(), "");
  EXPECT_EQ(reader.header().agent_address, client_.agentAddress().toStdString());
  EXPECT_GT(reader.header().start_wall_time_us, 1600000000000000u);
  ASSERT_EQ(static_cast<qint64>(reader.records().size()), recorder_.records());
  std::vector<uint64_t> telemetry_recorded;
  std::vector<uint32_t> scans;
  int localizations = 0, events = 0;
  for (size_t i = 0; i < reader.records().size(); ++i) {
    const std::optional<protocol::Message> m = reader.Read(i);
    ASSERT_TRUE(m);
    const Duration time = reader.records()[i].time;
    if (const auto* t = std::get_if<protocol::Telemetry>(&*m)) {
      telemetry_recorded.push_back(t->time_us);
      // The fake stamps the time it sent at, and the client receives in the same step.
      if (i > 0) {
        EXPECT_EQ(time, microseconds(t->time_us) - start);
      } else {
        EXPECT_EQ(time, Duration{0});
        EXPECT_EQ(t->time_us, snapshot_time_us);
      }
    } else if (const auto* s = std::get_if<protocol::LaserScan>(&*m)) {
      scans.push_back(s->scan_id);
      EXPECT_EQ(time, i == 1 ? Duration{0} : microseconds(s->time_us) - start);
    } else if (const auto* l = std::get_if<protocol::LocalizationStatus>(&*m)) {
      ++localizations;
      EXPECT_EQ(l->reason, "few walls");
      EXPECT_NEAR(ToSeconds(time), 1.0, 0.02);
    } else if (const auto* e = std::get_if<protocol::Event>(&*m)) {
      ++events;
      EXPECT_EQ(e->text, "wall close ahead");
      EXPECT_EQ(e->severity, protocol::Severity::kWarning);
    } else {
      ADD_FAILURE() << "unexpected " << protocol::InfoOf(*m).name;
    }
  }
  EXPECT_EQ(localizations, 1);
  EXPECT_EQ(events, 1);
  ASSERT_FALSE(telemetry_recorded.empty());
  EXPECT_EQ(std::vector<uint64_t>(telemetry_recorded.begin() + 1, telemetry_recorded.end()),
            telemetry_received);
  EXPECT_NEAR(telemetry_received.size(), 40, 1);  // 20 Hz for 2 s
  ASSERT_NEAR(scans.size(), 21, 1);               // the snapshot, then 10 Hz
  EXPECT_EQ(scans.front(), snapshot_scan);
  for (size_t i = 1; i < scans.size(); ++i) EXPECT_EQ(scans[i], scans[i - 1] + 1);
  std::filesystem::remove(path);
}

TEST_F(SessionRecorderTest, AFullDiskIsReportedNotACrash) {
  Run(Seconds(1));
  QSignalSpy recording(&recorder_, &SessionRecorder::recordingChanged);
  QString error;
  EXPECT_FALSE(recorder_.Start(QStringLiteral("/dev/full"), &error));
  EXPECT_EQ(error.toStdString(), "writing /dev/full: No space left on device");
  EXPECT_FALSE(recorder_.recording());
  EXPECT_EQ(recording.count(), 0);
  Run(Seconds(0.5));  // the client goes on without it
  EXPECT_EQ(recorder_.records(), 0);

  EXPECT_FALSE(recorder_.Start(QStringLiteral("/nonexistent/dir/session.ksession"), &error));
  EXPECT_NE(error.toStdString().find("No such file or directory"), std::string::npos);
}

TEST_F(SessionRecorderTest, FlushesWhileRecordingSoACrashLosesAtMostASecond) {
  const std::string path = TempPath("flush");
  Run(Seconds(1));
  QString error;
  ASSERT_TRUE(recorder_.Start(QString::fromStdString(path), &error)) << error.toStdString();
  Run(Seconds(3.05));
  SessionReader reader;  // read while the recorder still has the file open
  ASSERT_TRUE(reader.Open(path)) << reader.error();
  EXPECT_EQ(reader.problem(), "");
  EXPECT_GE(reader.duration(), Seconds(2.0));
  EXPECT_GT(reader.records().size(), 60u);
  recorder_.Stop();
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace kestrel::ocu::model

int main(int argc, char** argv) {
  QCoreApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
