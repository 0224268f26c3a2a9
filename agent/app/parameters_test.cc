#include "agent/app/parameters.h"

#include <gtest/gtest.h>

#include <fstream>

#include "shared/testing/test_files.h"

namespace kestrel::agent::app {
namespace {

using kestrel::testing::SourcePath;
using kestrel::testing::WriteTempFile;

TEST(ParamStoreTest, ShippedConfigLoadsAndEqualsTheDefaults) {
  ParamStore store(AgentParamSpecs());
  ASSERT_EQ(store.LoadYaml(SourcePath("resources/config/agent.yaml")), "");
  for (const ParamSpec& spec : AgentParamSpecs()) {
    EXPECT_DOUBLE_EQ(store.Get(spec.name), spec.default_value) << spec.name;
  }
}

TEST(ParamStoreTest, ShippedConfigSetsEveryParameter) {
  // A parameter missing from the shipped file would be undocumented for users.
  std::ifstream in(SourcePath("resources/config/agent.yaml"));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const ParamSpec& spec : AgentParamSpecs()) {
    const std::string leaf = spec.name.substr(spec.name.find('.') + 1);
    EXPECT_NE(text.find(leaf + ":"), std::string::npos) << spec.name;
  }
}

TEST(ParamStoreTest, UnknownKeyNamesTheKeyTheLineAndTheAllowedKeys) {
  ParamStore store(AgentParamSpecs());
  const std::string path = WriteTempFile("link:\n  port: 47801\n  lost_afterr_s: 2\n");
  const std::string error = store.LoadYaml(path);
  EXPECT_NE(error.find(":3: unknown key 'link.lost_afterr_s'"), std::string::npos) << error;
  EXPECT_NE(error.find("link.lost_after_s"), std::string::npos) << error;
}

TEST(ParamStoreTest, UnknownSectionNamesTheKnownSections) {
  ParamStore store(AgentParamSpecs());
  const std::string error = store.LoadYaml(WriteTempFile("lnk:\n  port: 47801\n"));
  EXPECT_NE(error.find(":2: unknown key 'lnk.port'; known sections: camera, collision, control, "
                       "failsafe, link, telemetry"),
            std::string::npos)
      << error;
}

TEST(ParamStoreTest, WrongTypeAndRangeAreErrorsWithTheAllowedValues) {
  ParamStore store(AgentParamSpecs());
  const std::string path =
      WriteTempFile("link:\n  port: fast\ncontrol:\n  max_speed_mps: 9\n  deadman_s: .nan\n");
  const std::string error = store.LoadYaml(path);
  EXPECT_NE(error.find(":2: link.port must be an integer in [0, 65535]"), std::string::npos)
      << error;
  EXPECT_NE(error.find(":4: control.max_speed_mps: 9 is outside [0.05, 3] m/s"), std::string::npos)
      << error;
  EXPECT_NE(error.find(":5: control.deadman_s: value must be a finite number"), std::string::npos)
      << error;
}

TEST(ParamStoreTest, SetRefusesWhatTheSpecForbids) {
  ParamStore store(AgentParamSpecs());
  EXPECT_EQ(store.Set("control.max_speed_mps", 0.8), "");
  EXPECT_DOUBLE_EQ(store.Get("control.max_speed_mps"), 0.8);
  EXPECT_NE(store.Set("control.max_speed_mps", 10).find("outside"), std::string::npos);
  EXPECT_NE(store.Set("link.port", 5000).find("read at start only"), std::string::npos);
  EXPECT_EQ(store.Set("link.port", 5000, /*at_start=*/true), "");
  EXPECT_NE(store.Set("telemetry.scan_decimation", 2.5, true).find("not an integer"),
            std::string::npos);
  EXPECT_NE(store.Set("no.such", 1).find("unknown parameter"), std::string::npos);
  EXPECT_DOUBLE_EQ(store.Get("control.max_speed_mps"), 0.8);  // refusals change nothing
}

TEST(ParamStoreTest, DescribeGivesRangeUnitAndValue) {
  ParamStore store(AgentParamSpecs());
  const auto one = store.Describe("link.lost_after_s");
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].unit, "s");
  EXPECT_DOUBLE_EQ(one[0].value, 1.0);
  EXPECT_EQ(one[0].settable_in_flight, 0);
  EXPECT_EQ(store.Describe().size(), AgentParamSpecs().size());
  EXPECT_TRUE(store.Describe("nope").empty());
}

}  // namespace
}  // namespace kestrel::agent::app
