#include "ocu/model/replay_agent.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <QCoreApplication>
#include <QSignalSpy>
#include <algorithm>
#include <filesystem>

#include "ocu/model/link_client.h"
#include "ocu/model/session_recorder.h"
#include "ocu/testing/fake_agent.h"
#include "shared/testing/sample_messages.h"

namespace kestrel::ocu::model {
namespace {

using std::chrono::milliseconds;

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("kestrel_replay_" + std::to_string(::getpid()) + "_" + name + ".ksession"))
      .string();
}

// Records 3 s of the fake agent through a LinkClient, with a localization status at about 1 s.
void RecordFakeAgent(const std::string& path) {
  const protocol::Key key = protocol::GenerateKey();
  testing::FakeAgent agent(testing::FakeAgentOptions(), key);
  ASSERT_TRUE(agent.ok());
  Time now{0};
  LinkClient client;
  client.SetClock([&now] { return now; });
  VehicleLinkOptions options;
  options.agent = *protocol::PeerAddress::Parse("127.0.0.1", agent.port());
  QString error;
  ASSERT_TRUE(client.Connect(options, key, &error)) << error.toStdString();
  client.SetPollingEnabled(false);
  SessionRecorder recorder(&client);
  auto run = [&](Duration d) {
    for (const Time end = now + d; now < end;) {
      now += milliseconds(10);
      agent.Poll(now);
      client.Poll(now);
    }
  };
  run(Seconds(1));
  ASSERT_TRUE(recorder.Start(QString::fromStdString(path), &error)) << error.toStdString();
  run(Seconds(1));
  protocol::LocalizationStatus localization;
  localization.time_us = ToMicros(now);
  localization.reason = "recorded at 1 s";
  agent.SendLocalization(localization, now);
  run(Seconds(2));
  recorder.Stop();
}

struct TimedMessage {
  Duration time;
  protocol::Message message;
};

protocol::MapUpdate MapSlice(uint32_t first, uint32_t count, uint32_t update_id) {
  protocol::MapUpdate m = kestrel::testing::SampleMapUpdate(count);
  m.epoch = 5;
  m.update_id = update_id;
  m.first_index = first;
  m.cloud_points = first + count;
  for (uint32_t i = 0; i < count; ++i) m.points[i].position_cm[0] = static_cast<int16_t>(first + i);
  return m;
}

// Two seconds of every kind of message an agent sends, written directly.
void WriteEveryKind(const std::string& path) {
  std::vector<TimedMessage> messages;
  messages.push_back({Duration{0}, kestrel::testing::SampleParamList(3)});
  for (int i = 0; i <= 40; ++i) {
    protocol::Telemetry t = kestrel::testing::SampleTelemetry();
    t.time_us = static_cast<uint64_t>(i);
    messages.push_back({milliseconds(50 * i), t});
  }
  messages.push_back({milliseconds(500), kestrel::testing::SampleLocalizationStatus()});
  messages.push_back({milliseconds(500), kestrel::testing::SampleCollisionStatus()});
  messages.push_back({milliseconds(500), kestrel::testing::SampleCameraStatus()});
  protocol::VideoFrame overview = kestrel::testing::SampleVideoFrame();
  overview.mode = protocol::VideoMode::kOverview;
  overview.capture_time_us = 1;
  messages.push_back({milliseconds(1000), overview});
  protocol::VideoFrame detail = kestrel::testing::SampleVideoFrame();
  detail.capture_time_us = 2;
  messages.push_back({milliseconds(1000), detail});
  messages.push_back({milliseconds(1000), MapSlice(0, 3, 1)});
  messages.push_back({milliseconds(1200), kestrel::testing::SampleEvent()});
  messages.push_back({milliseconds(1500), MapSlice(3, 2, 2)});
  std::stable_sort(messages.begin(), messages.end(),
                   [](const TimedMessage& a, const TimedMessage& b) { return a.time < b.time; });
  SessionWriter writer;
  SessionHeader header;
  header.agent_address = "127.0.0.1:1";
  ASSERT_TRUE(writer.Open(path, header)) << writer.error();
  for (const TimedMessage& m : messages) ASSERT_TRUE(writer.Append(m.time, m.message));
  ASSERT_TRUE(writer.Close());
}

// The replay of a session and an ordinary LinkClient watching it, on a manual clock.
class ReplayAgentTest : public ::testing::Test {
 protected:
  void Open(const std::string& path) {
    path_ = path;
    key_ = protocol::GenerateKey();
    replay_ = std::make_unique<ReplayAgent>(path, ReplayAgentOptions(), key_);
    ASSERT_TRUE(replay_->ok()) << replay_->error();
    client_.SetClock([this] { return now_; });
    VehicleLinkOptions options;
    options.agent = *protocol::PeerAddress::Parse("127.0.0.1", replay_->port());
    QString error;
    ASSERT_TRUE(client_.Connect(options, key_, &error)) << error.toStdString();
    client_.SetPollingEnabled(false);
    Run(Seconds(0.5));
    ASSERT_EQ(client_.linkState(), LinkClient::State::Up);
  }
  void TearDown() override {
    if (!path_.empty()) std::filesystem::remove(path_);
  }

  void Run(Duration duration) {
    for (const Time end = now_ + duration; now_ < end;) Step();
  }
  void Step() {
    now_ += kStep;
    replay_->Poll(now_);
    client_.Poll(now_);
  }
  // The recorded messages of type T, with their times.
  template <class T>
  std::vector<std::pair<Duration, T>> Recorded() {
    SessionReader reader;
    EXPECT_TRUE(reader.Open(path_));
    std::vector<std::pair<Duration, T>> out;
    for (size_t i = 0; i < reader.records().size(); ++i) {
      std::optional<protocol::Message> m = reader.Read(i);
      if (auto* t = m ? std::get_if<T>(&*m) : nullptr)
        out.emplace_back(reader.records()[i].time, *t);
    }
    return out;
  }

  static constexpr Duration kStep = milliseconds(5);
  std::string path_;
  protocol::Key key_;
  Time now_{0};
  std::unique_ptr<ReplayAgent> replay_;
  LinkClient client_;
};

class ReplaySpeedTest : public ReplayAgentTest, public ::testing::WithParamInterface<double> {};

TEST_P(ReplaySpeedTest, ReproducesTheTelemetryAndScansAtTheirTimes) {
  const double speed = GetParam();
  const std::string path = TempPath("speed");
  RecordFakeAgent(path);
  Open(path);
  const auto telemetry = Recorded<protocol::Telemetry>();
  const auto scans = Recorded<protocol::LaserScan>();
  ASSERT_GT(telemetry.size(), 55u);
  ASSERT_GT(scans.size(), 28u);
  // Paused at the start, the windows show the first moment.
  ASSERT_TRUE(client_.telemetry());
  EXPECT_EQ(client_.telemetry()->time_us, telemetry.front().second.time_us);
  ASSERT_TRUE(client_.scan());
  EXPECT_EQ(client_.scan()->scan_id, scans.front().second.scan_id);

  std::vector<std::pair<Time, uint64_t>> telemetry_seen;
  std::vector<std::pair<Time, uint32_t>> scans_seen;
  QObject::connect(&client_, &LinkClient::telemetryChanged, &client_,
                   [&] { telemetry_seen.emplace_back(now_, client_.telemetry()->time_us); });
  QObject::connect(&client_, &LinkClient::scanChanged, &client_,
                   [&] { scans_seen.emplace_back(now_, client_.scan()->scan_id); });
  replay_->SetSpeed(speed, now_);
  const Time start = now_;
  replay_->Play(now_);
  while (!replay_->ended() && now_ - start < Seconds(10)) Step();
  Run(Seconds(0.1));
  EXPECT_TRUE(replay_->ended());
  EXPECT_FALSE(replay_->playing());
  EXPECT_EQ(replay_->position(), replay_->duration());

  ASSERT_EQ(telemetry_seen.size(), telemetry.size() - 1);
  for (size_t i = 0; i < telemetry_seen.size(); ++i) {
    SCOPED_TRACE(i);
    const auto& [time, recorded] = telemetry[i + 1];
    EXPECT_EQ(telemetry_seen[i].second, recorded.time_us);
    const double expected_s = ToSeconds(time) / speed;
    EXPECT_NEAR(ToSeconds(telemetry_seen[i].first - start), expected_s, ToSeconds(kStep) + 1e-6);
  }
  ASSERT_EQ(scans_seen.size(), scans.size() - 1);
  for (size_t i = 0; i < scans_seen.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(scans_seen[i].second, scans[i + 1].second.scan_id);
    EXPECT_NEAR(ToSeconds(scans_seen[i].first - start), ToSeconds(scans[i + 1].first) / speed,
                ToSeconds(kStep) + 1e-6);
  }
  EXPECT_EQ(client_.linkState(), LinkClient::State::Up);
}

INSTANTIATE_TEST_SUITE_P(Speeds, ReplaySpeedTest, ::testing::Values(1.0, 4.0));

TEST_F(ReplayAgentTest, PauseStopsTheFlowAndPlayGoesOnFromThere) {
  const std::string path = TempPath("pause");
  RecordFakeAgent(path);
  Open(path);
  QSignalSpy telemetry(&client_, &LinkClient::telemetryChanged);
  replay_->Play(now_);
  Run(Seconds(1));
  EXPECT_NEAR(telemetry.count(), 20, 1);
  replay_->Pause(now_);
  const Duration paused_at = replay_->position();
  EXPECT_EQ(paused_at, Seconds(1));
  telemetry.clear();
  Run(Seconds(2));
  EXPECT_EQ(telemetry.count(), 0);
  EXPECT_EQ(replay_->position(), paused_at);
  EXPECT_EQ(client_.linkState(), LinkClient::State::Up);  // heartbeats go on
  replay_->Play(now_);
  Run(Seconds(0.5));
  EXPECT_NEAR(telemetry.count(), 10, 1);
  EXPECT_EQ(replay_->position(), Seconds(1.5));
}

TEST_F(ReplayAgentTest, SeekShowsTheStateAtTheSoughtTime) {
  const std::string path = TempPath("seek");
  RecordFakeAgent(path);
  Open(path);
  const auto telemetry = Recorded<protocol::Telemetry>();
  const auto scans = Recorded<protocol::LaserScan>();
  auto latest_before = [](const auto& recorded, Duration t) {
    auto it = std::find_if(recorded.rbegin(), recorded.rend(),
                           [t](const auto& r) { return r.first <= t; });
    return it->second;
  };
  for (double t_s : {2.0, 0.5, 2.73}) {
    SCOPED_TRACE(t_s);
    replay_->Seek(Seconds(t_s), now_);
    Step();
    EXPECT_EQ(replay_->position(), Seconds(t_s));
    ASSERT_TRUE(client_.telemetry());
    EXPECT_EQ(client_.telemetry()->time_us, latest_before(telemetry, Seconds(t_s)).time_us);
    EXPECT_EQ(client_.scan()->scan_id, latest_before(scans, Seconds(t_s)).scan_id);
    if (t_s > 1.1) {
      ASSERT_TRUE(client_.localization());
      EXPECT_EQ(client_.localization()->reason, "recorded at 1 s");
    }
  }
  QSignalSpy telemetry_changed(&client_, &LinkClient::telemetryChanged);
  Run(Seconds(0.5));  // a seek does not play
  EXPECT_EQ(telemetry_changed.count(), 0);
  replay_->Seek(Seconds(100), now_);
  EXPECT_EQ(replay_->position(), replay_->duration());
}

TEST_F(ReplayAgentTest, RefusesEveryCommand) {
  const std::string path = TempPath("refuse");
  WriteEveryKind(path);
  Open(path);
  QSignalSpy rejected(&client_, &LinkClient::commandRejected);
  QSignalSpy param(&client_, &LinkClient::paramAnswered);
  QSignalSpy camera(&client_, &LinkClient::cameraCommandAnswered);
  client_.takeControl();
  client_.sendVelocity(0.5, 0, 0, 0);
  client_.setParam(QStringLiteral("max_speed_mps"), 1.0);
  client_.selectAoi(QRectF(10, 10, 20, 20));
  Run(Seconds(0.5));
  ASSERT_EQ(rejected.count(), 2);
  for (const QList<QVariant>& r : rejected) EXPECT_EQ(r.at(1).toString(), "refused: replay");
  ASSERT_EQ(param.count(), 1);
  EXPECT_FALSE(param.at(0).at(2).toBool());
  EXPECT_EQ(param.at(0).at(3).toString(), "refused: replay");
  ASSERT_EQ(camera.count(), 1);
  EXPECT_FALSE(camera.at(0).at(1).toBool());
  EXPECT_EQ(replay_->requests_refused(), 4u);
  EXPECT_FALSE(client_.hasControl());
}

TEST_F(ReplayAgentTest, EveryKindReachesTheWindowsAndRecordsAgain) {
  const std::string path = TempPath("every_kind");
  WriteEveryKind(path);
  Open(path);
  const std::string again = TempPath("every_kind_again");
  SessionRecorder recorder(&client_);
  QString error;
  ASSERT_TRUE(recorder.Start(QString::fromStdString(again), &error)) << error.toStdString();
  QSignalSpy events(&client_, &LinkClient::eventReceived);
  QSignalSpy params(&client_, &LinkClient::paramsChanged);
  client_.requestParams();  // before the list's time: the recorded one all the same
  replay_->Play(now_);
  Run(Seconds(2.2));
  EXPECT_TRUE(replay_->ended());
  EXPECT_EQ(client_.telemetry()->time_us, 40u);
  ASSERT_TRUE(client_.localization());
  EXPECT_EQ(client_.localization()->reason, kestrel::testing::SampleLocalizationStatus().reason);
  ASSERT_TRUE(client_.collision());
  EXPECT_EQ(client_.collision()->guards.size(),
            kestrel::testing::SampleCollisionStatus().guards.size());
  ASSERT_TRUE(client_.camera());
  EXPECT_EQ(client_.camera()->last_error, "archive: disk full");
  ASSERT_TRUE(client_.overview());
  EXPECT_EQ(client_.overview()->capture_time_us, 1u);
  ASSERT_TRUE(client_.detail());
  EXPECT_EQ(client_.detail()->capture_time_us, 2u);
  EXPECT_EQ(client_.detail()->data, kestrel::testing::SampleVideoFrame().data);
  ASSERT_EQ(events.count(), 1);
  EXPECT_EQ(events.at(0).at(1).toString().toStdString(), kestrel::testing::SampleEvent().text);
  EXPECT_GE(params.count(), 1);
  EXPECT_EQ(client_.params().size(), 3u);
  const MapCloud& cloud = client_.link()->map_cloud();
  ASSERT_EQ(cloud.points.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(cloud.points[i].position_cm[0], i);
  EXPECT_EQ(client_.link()->wall_lines().size(), 2u);

  recorder.Stop();
  SessionReader reader;
  ASSERT_TRUE(reader.Open(again)) << reader.error();
  std::set<protocol::MessageId> kinds;
  size_t map_points = 0;
  for (size_t i = 0; i < reader.records().size(); ++i) {
    kinds.insert(reader.records()[i].id);
    std::optional<protocol::Message> m = reader.Read(i);
    if (auto* u = std::get_if<protocol::MapUpdate>(&*m)) {
      EXPECT_EQ(u->first_index, map_points);
      map_points += u->points.size();
    }
  }
  using protocol::MessageId;
  EXPECT_EQ(kinds, (std::set<MessageId>{MessageId::kTelemetry, MessageId::kLocalizationStatus,
                                        MessageId::kCollisionStatus, MessageId::kVideoFrame,
                                        MessageId::kCameraStatus, MessageId::kMapUpdate,
                                        MessageId::kEvent, MessageId::kParamList}));
  EXPECT_EQ(map_points, 5u);
  std::filesystem::remove(again);
}

TEST_F(ReplayAgentTest, SeekingBackShowsTheMapAsItWasThen) {
  const std::string path = TempPath("map");
  WriteEveryKind(path);
  Open(path);
  const MapCloud& cloud = client_.link()->map_cloud();
  replay_->Seek(Seconds(1.7), now_);
  Step();
  EXPECT_EQ(cloud.points.size(), 5u);
  replay_->Seek(Seconds(1.2), now_);
  Step();
  EXPECT_EQ(cloud.points.size(), 3u);
  replay_->Seek(Seconds(0.5), now_);
  Step();
  EXPECT_EQ(cloud.points.size(), 0u);
  EXPECT_EQ(cloud.rejected, 0u);
  replay_->Play(now_);
  Run(Seconds(1.6));
  EXPECT_EQ(cloud.points.size(), 5u);
  EXPECT_EQ(cloud.rejected, 0u);
}

TEST_F(ReplayAgentTest, PlayAfterTheEndStartsOver) {
  const std::string path = TempPath("end");
  WriteEveryKind(path);
  Open(path);
  replay_->SetSpeed(100, now_);
  EXPECT_EQ(replay_->speed(), ReplayAgent::kMaxSpeed);
  replay_->Play(now_);
  Run(Seconds(0.3));
  EXPECT_TRUE(replay_->ended());
  EXPECT_EQ(client_.telemetry()->time_us, 40u);
  replay_->SetSpeed(0.01, now_);
  EXPECT_EQ(replay_->speed(), ReplayAgent::kMinSpeed);
  replay_->Play(now_);
  Step();
  EXPECT_TRUE(replay_->playing());
  EXPECT_LT(replay_->position(), milliseconds(5));
  EXPECT_EQ(client_.telemetry()->time_us, 0u);
}

TEST(ReplayAgentOpenTest, SaysWhyASessionCannotBeReplayed) {
  ReplayAgent missing(TempPath("missing"), ReplayAgentOptions(), protocol::GenerateKey());
  EXPECT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("No such file"), std::string::npos) << missing.error();
}

TEST(ReplayAgentOpenTest, ACutSessionReplaysUpToTheCut) {
  const std::string path = TempPath("cut");
  WriteEveryKind(path);
  SessionReader whole;
  ASSERT_TRUE(whole.Open(path));
  std::filesystem::resize_file(path, whole.records()[20].offset + 7);
  ReplayAgent replay(path, ReplayAgentOptions(), protocol::GenerateKey());
  ASSERT_TRUE(replay.ok()) << replay.error();
  EXPECT_EQ(replay.session().records().size(), 20u);
  EXPECT_NE(replay.session().problem().find("truncated"), std::string::npos);
  EXPECT_EQ(replay.duration(), whole.records()[19].time);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace kestrel::ocu::model

int main(int argc, char** argv) {
  QCoreApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
