#include "ocu/model/session_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "shared/protocol/datagram.h"
#include "shared/testing/sample_messages.h"

namespace kestrel::ocu::model {
namespace {

using std::chrono::milliseconds;

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("kestrel_session_" + std::to_string(::getpid()) + "_" + name + ".ksession"))
      .string();
}

std::vector<uint8_t> Encoded(const protocol::Message& m) {
  std::vector<uint8_t> out;
  protocol::EncodeMessage(m, &out);
  return out;
}

SessionHeader SampleHeader() {
  SessionHeader h;
  h.start_wall_time_us = 1700000000123456;
  h.agent_address = "127.0.0.1:47100";
  return h;
}

// Writes n telemetry records, 50 ms apart, with time_us = record index.
void WriteTelemetry(const std::string& path, int n) {
  SessionWriter writer;
  ASSERT_TRUE(writer.Open(path, SampleHeader())) << writer.error();
  for (int i = 0; i < n; ++i) {
    protocol::Telemetry t = testing::SampleTelemetry();
    t.time_us = static_cast<uint64_t>(i);
    ASSERT_TRUE(writer.Append(milliseconds(50 * i), t));
  }
  ASSERT_TRUE(writer.Close()) << writer.error();
}

void FlipByte(const std::string& path, uint64_t offset) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(offset));
  const char c = static_cast<char>(f.get() ^ 0x40);
  f.seekp(static_cast<std::streamoff>(offset));
  f.put(c);
}

TEST(SessionFileTest, EveryMessageRoundTripsWithItsTime) {
  const std::string path = TempPath("round_trip");
  const std::vector<protocol::Message> messages = testing::SampleMessages();
  SessionWriter writer;
  ASSERT_TRUE(writer.Open(path, SampleHeader())) << writer.error();
  for (size_t i = 0; i < messages.size(); ++i)
    ASSERT_TRUE(writer.Append(milliseconds(10 * static_cast<int>(i)), messages[i]));
  EXPECT_EQ(writer.records(), messages.size());
  ASSERT_TRUE(writer.Close());
  EXPECT_EQ(std::filesystem::file_size(path), writer.bytes());

  SessionReader reader;
  ASSERT_TRUE(reader.Open(path)) << reader.error();
  EXPECT_EQ(reader.header().protocol_version, protocol::kProtocolVersion);
  EXPECT_EQ(reader.header().start_wall_time_us, 1700000000123456u);
  EXPECT_EQ(reader.header().agent_address, "127.0.0.1:47100");
  EXPECT_EQ(reader.problem(), "");
  EXPECT_FALSE(reader.problem_offset());
  ASSERT_EQ(reader.records().size(), messages.size());
  EXPECT_EQ(reader.duration(), milliseconds(10 * static_cast<int>(messages.size() - 1)));
  for (size_t i = 0; i < messages.size(); ++i) {
    SCOPED_TRACE(protocol::InfoOf(messages[i]).name);
    const SessionRecordInfo& info = reader.records()[i];
    EXPECT_EQ(info.time, milliseconds(10 * static_cast<int>(i)));
    EXPECT_EQ(info.id, protocol::InfoOf(messages[i]).id);
    EXPECT_EQ(info.video_mode.has_value(), info.id == protocol::MessageId::kVideoFrame);
    const std::optional<protocol::Message> read = reader.Read(i);
    ASSERT_TRUE(read) << reader.error();
    EXPECT_EQ(Encoded(*read), Encoded(messages[i]));
  }
  std::filesystem::remove(path);
}

TEST(SessionFileTest, FirstAfterFindsTheRecordsPastATime) {
  const std::string path = TempPath("first_after");
  WriteTelemetry(path, 10);
  SessionReader reader;
  ASSERT_TRUE(reader.Open(path)) << reader.error();
  EXPECT_EQ(reader.FirstAfter(milliseconds(-1)), 0u);
  EXPECT_EQ(reader.FirstAfter(milliseconds(0)), 1u);
  EXPECT_EQ(reader.FirstAfter(milliseconds(149)), 3u);
  EXPECT_EQ(reader.FirstAfter(milliseconds(150)), 4u);
  EXPECT_EQ(reader.FirstAfter(milliseconds(450)), 10u);
  std::filesystem::remove(path);
}

TEST(SessionFileTest, ATimeBeforeTheLastIsWrittenAsTheLast) {
  const std::string path = TempPath("monotonic");
  SessionWriter writer;
  ASSERT_TRUE(writer.Open(path, SampleHeader()));
  ASSERT_TRUE(writer.Append(milliseconds(100), testing::SampleTelemetry()));
  ASSERT_TRUE(writer.Append(milliseconds(40), testing::SampleTelemetry()));
  ASSERT_TRUE(writer.Close());
  SessionReader reader;
  ASSERT_TRUE(reader.Open(path));
  ASSERT_EQ(reader.records().size(), 2u);
  EXPECT_EQ(reader.records()[1].time, milliseconds(100));
  std::filesystem::remove(path);
}

TEST(SessionFileTest, ACutRecordEndsTheIndexAndKeepsEveryRecordBefore) {
  const std::string path = TempPath("cut");
  WriteTelemetry(path, 10);
  SessionReader whole;
  ASSERT_TRUE(whole.Open(path));
  ASSERT_EQ(whole.records().size(), 10u);
  const uint64_t record7 = whole.records()[7].offset;

  for (uint64_t into : {uint64_t{3}, uint64_t{20}}) {  // inside the size field; inside the payload
    SCOPED_TRACE(into);
    std::filesystem::resize_file(path, record7 + into);
    SessionReader reader;
    ASSERT_TRUE(reader.Open(path)) << reader.error();
    ASSERT_EQ(reader.records().size(), 7u);
    EXPECT_EQ(reader.problem_offset(), record7);
    EXPECT_NE(reader.problem().find("truncated"), std::string::npos) << reader.problem();
    EXPECT_NE(reader.problem().find("offset " + std::to_string(record7)), std::string::npos);
    for (size_t i = 0; i < 7; ++i) {
      const std::optional<protocol::Message> m = reader.Read(i);
      ASSERT_TRUE(m);
      EXPECT_EQ(std::get<protocol::Telemetry>(*m).time_us, i);
    }
    EXPECT_EQ(reader.duration(), milliseconds(300));
  }
  std::filesystem::remove(path);
}

TEST(SessionFileTest, CorruptBytesAreReportedWithTheirRecord) {
  const std::string path = TempPath("corrupt");
  WriteTelemetry(path, 10);
  SessionReader whole;
  ASSERT_TRUE(whole.Open(path));
  const uint64_t record4 = whole.records()[4].offset;

  FlipByte(path, record4 + 12 + 11);  // a float of the position: it would still decode
  SessionReader reader;
  ASSERT_TRUE(reader.Open(path)) << reader.error();
  EXPECT_EQ(reader.records().size(), 4u);
  EXPECT_EQ(reader.problem_offset(), record4);
  EXPECT_NE(reader.problem().find("CRC mismatch"), std::string::npos) << reader.problem();
  FlipByte(path, record4 + 12 + 11);

  FlipByte(path, record4 + 3);  // the size field's top byte: 1 GiB more than the file holds
  SessionReader lying;
  ASSERT_TRUE(lying.Open(path)) << lying.error();
  EXPECT_EQ(lying.records().size(), 4u);
  EXPECT_NE(lying.problem().find("payload size"), std::string::npos) << lying.problem();
  std::filesystem::remove(path);
}

TEST(SessionFileTest, RefusesWhatIsNotASession) {
  const std::string path = TempPath("not_a_session");
  std::ofstream(path) << "hello, this is not a session";
  SessionReader reader;
  EXPECT_FALSE(reader.Open(path));
  EXPECT_NE(reader.error().find("not a Kestrel session file"), std::string::npos);

  WriteTelemetry(path, 1);
  FlipByte(path, 10);  // the protocol version, under the header's CRC
  EXPECT_FALSE(reader.Open(path));
  EXPECT_NE(reader.error().find("header corrupt"), std::string::npos) << reader.error();

  EXPECT_FALSE(reader.Open(TempPath("missing")));
  EXPECT_NE(reader.error().find("No such file"), std::string::npos) << reader.error();
  std::filesystem::remove(path);
}

TEST(SessionFileTest, FlushesToTheFileOncePerSecondOfRecordTime) {
  const std::string path = TempPath("flush");
  SessionWriter writer;
  ASSERT_TRUE(writer.Open(path, SampleHeader()));
  const uint64_t header_bytes = std::filesystem::file_size(path);
  EXPECT_EQ(header_bytes, writer.bytes());
  for (int i = 1; i < 20; ++i)
    ASSERT_TRUE(writer.Append(milliseconds(50 * i), testing::SampleTelemetry()));
  EXPECT_EQ(std::filesystem::file_size(path), header_bytes);  // 0.95 s: still buffered
  ASSERT_TRUE(writer.Append(milliseconds(1000), testing::SampleTelemetry()));
  EXPECT_EQ(std::filesystem::file_size(path), writer.bytes());
  ASSERT_TRUE(writer.Append(milliseconds(1100), testing::SampleTelemetry()));
  EXPECT_TRUE(writer.FlushIfDue(milliseconds(1900)));
  EXPECT_LT(std::filesystem::file_size(path), writer.bytes());
  EXPECT_TRUE(writer.FlushIfDue(milliseconds(2000)));  // idle, but a second has passed
  EXPECT_EQ(std::filesystem::file_size(path), writer.bytes());
  ASSERT_TRUE(writer.Close());
  std::filesystem::remove(path);
}

TEST(SessionFileTest, AFullDiskIsAnErrorThatSaysSo) {
  SessionWriter writer;
  EXPECT_FALSE(writer.Open("/dev/full", SampleHeader()));
  EXPECT_EQ(writer.error(), "writing /dev/full: No space left on device");
  EXPECT_FALSE(writer.is_open());
  EXPECT_FALSE(writer.Append(milliseconds(0), testing::SampleTelemetry()));
  EXPECT_FALSE(writer.Close());
}

}  // namespace
}  // namespace kestrel::ocu::model
