// The parameters panel against the real agent in the twin, in lockstep over loopback: the list
// arrives, an edit without the control lease is refused with the agent's reason, an edit in range
// is set on the agent, one out of range never leaves the OCU, one the agent refuses (a critical
// battery level above the low one) shows the agent's reason and changes nothing.

#include <gtest/gtest.h>

#include <QApplication>
#include <QDoubleSpinBox>
#include <QElapsedTimer>
#include <QThread>
#include <functional>

#include "agent/app/agent.h"
#include "ocu/model/link_client.h"
#include "ocu/model/parameter_table.h"
#include "ocu/widgets/parameters_panel.h"
#include "shared/testing/test_files.h"

namespace kestrel {
namespace {

using ocu::model::LinkClient;
using ocu::model::ParameterTable;

class OcuParametersTest : public ::testing::Test {
 protected:
  void SetUp() override {
    key_.fill(4);
    agent::app::ParamStore params(agent::app::AgentParamSpecs());
    params.Set("link.port", 0, /*at_start=*/true);
    agent::app::AgentSetup setup;
    setup.world_path = testing::SourcePath("resources/worlds/room.yaml");
    setup.seed = 1;
    setup.bind_address = "127.0.0.1";
    setup.key = key_;
    setup.log = [](const std::string&) {};
    std::string error;
    agent_ = agent::app::Agent::Create(setup, std::move(params), &error);
    ASSERT_TRUE(agent_) << error;
    client_.SetClock([this] { return now_; });
    ocu::model::VehicleLinkOptions o;
    o.agent = protocol::PeerAddress{0x7F000001, agent_->socket()->port()};
    o.bind_address = "127.0.0.1";
    QString error_text;
    ASSERT_TRUE(client_.Connect(o, key_, &error_text)) << error_text.toStdString();
    client_.SetPollingEnabled(false);
    ASSERT_TRUE(RunUntil(3.0, [&] { return client_.linkState() == LinkClient::State::Up; }));
    client_.requestParams();
    ASSERT_TRUE(RunUntil(2.0, [&] { return client_.params().size() > 20; }));
  }

  // Steps the agent and the OCU in 5 ms of sim time until done() or the time is up.
  bool RunUntil(double seconds, const std::function<bool()>& done) {
    const Time end = now_ + Seconds(seconds);
    while (now_ < end) {
      now_ += std::chrono::milliseconds(5);
      agent_->RunUntil(now_);
      client_.Poll(now_);
      QCoreApplication::processEvents();
      if (done && done()) return true;
    }
    return false;
  }

  // Sets a value through the table, as the panel's editor does, and waits for the answer.
  ParameterTable::EditState Edit(ParameterTable& table, const QString& name, double value) {
    const int row = table.RowOf(name);
    EXPECT_GE(row, 0) << name.toStdString();
    if (row < 0) return ParameterTable::EditState::kNone;
    if (!table.setData(table.index(row, ParameterTable::kValue), value)) {
      return table.StateAt(row);  // refused before sending
    }
    RunUntil(2.0, [&] {
      return table.StateAt(table.RowOf(name)) != ParameterTable::EditState::kSending;
    });
    return table.StateAt(table.RowOf(name));
  }

  protocol::Key key_;
  std::unique_ptr<agent::app::Agent> agent_;
  LinkClient client_;
  Time now_{};
};

TEST_F(OcuParametersTest, EditsRoundTripAndRefusalsSayWhy) {
  ParameterTable table(&client_);
  ocu::widgets::ParametersPanel panel(&table, &client_);
  ASSERT_EQ(table.rowCount(), static_cast<int>(client_.params().size()));
  const int speed_row = table.RowOf(QStringLiteral("control.max_speed_mps"));
  ASSERT_GE(speed_row, 0);
  EXPECT_EQ(table.data(table.index(speed_row, ParameterTable::kUnit)).toString(),
            QStringLiteral("m/s"));
  EXPECT_EQ(table.data(table.index(speed_row, ParameterTable::kRange)).toString(),
            QStringLiteral("0.05 … 3"));

  // Without the control lease the agent refuses, and says so.
  EXPECT_EQ(Edit(table, QStringLiteral("control.max_speed_mps"), 0.8),
            ParameterTable::EditState::kRefused);
  EXPECT_TRUE(table.ReasonAt(speed_row).contains(QStringLiteral("take control")))
      << table.ReasonAt(speed_row).toStdString();
  EXPECT_DOUBLE_EQ(agent_->params().Get("control.max_speed_mps"), 1.0);
  client_.takeControl();
  ASSERT_TRUE(RunUntil(2.0, [&] { return client_.hasControl(); }));

  // In range: set on the agent, and the table shows the agent's new value.
  EXPECT_EQ(Edit(table, QStringLiteral("control.max_speed_mps"), 0.8),
            ParameterTable::EditState::kAccepted)
      << table.ReasonAt(speed_row).toStdString();
  EXPECT_DOUBLE_EQ(agent_->params().Get("control.max_speed_mps"), 0.8);
  EXPECT_EQ(table
                .data(table.index(table.RowOf(QStringLiteral("control.max_speed_mps")),
                                  ParameterTable::kValue))
                .toString(),
            QStringLiteral("0.8"));

  // Out of range: refused here, never sent; the agent keeps its value.
  EXPECT_EQ(Edit(table, QStringLiteral("control.max_speed_mps"), 7.0),
            ParameterTable::EditState::kRefused);
  EXPECT_TRUE(table.ReasonAt(table.RowOf(QStringLiteral("control.max_speed_mps")))
                  .contains(QStringLiteral("outside its range")));
  EXPECT_DOUBLE_EQ(agent_->params().Get("control.max_speed_mps"), 0.8);
  EXPECT_TRUE(panel.refusal()->text().contains(QStringLiteral("control.max_speed_mps")));

  // In range but inconsistent: the agent refuses and says why; nothing changes.
  EXPECT_EQ(Edit(table, QStringLiteral("failsafe.battery_critical_percent"), 40),
            ParameterTable::EditState::kRefused);
  const QString reason =
      table.ReasonAt(table.RowOf(QStringLiteral("failsafe.battery_critical_percent")));
  EXPECT_TRUE(reason.contains(QStringLiteral("battery"))) << reason.toStdString();
  EXPECT_DOUBLE_EQ(agent_->params().Get("failsafe.battery_critical_percent"), 15);
  EXPECT_TRUE(panel.refusal()->text().contains(QStringLiteral("battery_critical_percent")));

  // A whole-number parameter refuses a fraction before sending.
  EXPECT_EQ(Edit(table, QStringLiteral("collision.sectors"), 6.5),
            ParameterTable::EditState::kRefused);
  EXPECT_EQ(agent_->params().Get("collision.sectors"), 6);
}

// Types the filter, then lets the line edit's clear button finish fading in: Qt deletes that
// animation when it stops, and one cut short by the test's end would be reported as a leak.
void SetFilter(ocu::widgets::ParametersPanel& panel, const QString& text) {
  panel.filter()->setText(text);
  QElapsedTimer timer;
  timer.start();
  while (timer.elapsed() < 400) {
    QCoreApplication::processEvents(QEventLoop::AllEvents, 10);
    QThread::msleep(5);
  }
}

TEST_F(OcuParametersTest, TheFilterAndTheEditorKeepToTheParameter) {
  ParameterTable table(&client_);
  ocu::widgets::ParametersPanel panel(&table, &client_);
  panel.resize(800, 600);
  panel.show();
  SetFilter(panel, QStringLiteral("collision."));
  ASSERT_GT(panel.proxy()->rowCount(), 5);
  for (int r = 0; r < panel.proxy()->rowCount(); ++r) {
    EXPECT_TRUE(panel.proxy()
                    ->index(r, ParameterTable::kName)
                    .data()
                    .toString()
                    .startsWith(QStringLiteral("collision.")));
  }
  // The value editor of collision.d_min_m is bounded by its range.
  SetFilter(panel, QStringLiteral("collision.d_min_m"));
  ASSERT_EQ(panel.proxy()->rowCount(), 1);
  const QModelIndex value = panel.proxy()->index(0, ParameterTable::kValue);
  panel.view()->edit(value);
  QCoreApplication::processEvents();
  auto* editor = panel.view()->findChild<QDoubleSpinBox*>();
  ASSERT_NE(editor, nullptr);
  EXPECT_DOUBLE_EQ(editor->minimum(), 0.1);
  EXPECT_DOUBLE_EQ(editor->maximum(), 3.0);
  EXPECT_DOUBLE_EQ(editor->value(), 0.5);
}

}  // namespace
}  // namespace kestrel

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
