#include "agent/link/operator_link.h"

#include <gtest/gtest.h>

#include <deque>

namespace kestrel::agent::link {
namespace {

using protocol::AckResult;
using protocol::Command;
using protocol::CommandAck;
using protocol::CommandType;
using protocol::LinkEndpoint;
using protocol::PeerAddress;

class RecordingHandler : public OperatorHandler {
 public:
  std::string ExecuteCommand(const Command& c, Time) override {
    executed.push_back(c.type);
    return "";
  }
  std::string SetParam(const std::string& name, double) override {
    set.push_back(name);
    return "";
  }
  std::vector<protocol::ParamInfo> DescribeParams(const std::string&) override { return {}; }
  void OnControllerLost(Time) override { ++lost; }
  std::string ExecuteCameraCommand(const protocol::CameraCommand& c, Time) override {
    camera.push_back(c.type);
    return c.type == protocol::CameraCommandType::kSelectAoi ? "no map points inside the rectangle"
                                                             : "";
  }
  std::vector<protocol::CameraCommandType> camera;
  std::vector<CommandType> executed;
  std::vector<std::string> set;
  int lost = 0;
};

// An agent link and two OCU endpoints wired in memory; an OCU can be cut off.
class OperatorLinkTest : public ::testing::Test {
 protected:
  struct Datagram {
    PeerAddress from, to;
    std::vector<uint8_t> bytes;
  };
  OperatorLinkTest() {
    key_.fill(7);
    agent_ = std::make_unique<OperatorLink>(protocol::EndpointOptions{}, key_, Sender(kAgent),
                                            [](const std::string&) {});
    for (int i = 0; i < 2; ++i) {
      protocol::EndpointOptions o;
      o.direction = protocol::Direction::kOcuToAgent;
      ocu_[i] = std::make_unique<LinkEndpoint>(o, key_, Sender(kOcu[i]), [](const std::string&) {});
      ocu_[i]->AddPeer(kAgent, now_);
    }
  }
  LinkEndpoint::SendFn Sender(PeerAddress from) {
    return [this, from](const PeerAddress& to, const std::vector<uint8_t>& d) {
      wire_.push_back({from, to, d});
    };
  }
  // Advances time by dt_s in 10 ms steps, delivering datagrams except to or from cut OCUs.
  void Run(double dt_s) {
    for (int step = 0; step < static_cast<int>(dt_s * 100 + 0.5); ++step) {
      now_ += Seconds(0.01);
      while (!wire_.empty()) {
        Datagram d = std::move(wire_.front());
        wire_.pop_front();
        const bool cut = (d.from == kOcu[0] || d.to == kOcu[0])
                             ? cut_[0]
                             : (d.from == kOcu[1] || d.to == kOcu[1]) && cut_[1];
        if (cut) continue;
        if (d.to == kAgent) {
          agent_->OnDatagram(d.from, d.bytes.data(), d.bytes.size(), now_);
        } else {
          for (int i = 0; i < 2; ++i) {
            if (d.to == kOcu[i]) ocu_[i]->OnDatagram(d.from, d.bytes.data(), d.bytes.size(), now_);
          }
        }
      }
      agent_->Update(now_, handler_);
      for (auto& o : ocu_) {
        o->Update(now_);
        for (auto& r : o->TakeReceived()) {
          if (auto* e = std::get_if<protocol::Event>(&r.message)) {
            events_.push_back(e->text);
            o->Respond(r.from, e->command_id, CommandAck{}, now_);
          }
        }
      }
    }
  }
  // Sends a command from OCU i and returns its ack after letting the link run.
  CommandAck Send(int i, CommandType type) {
    Command c;
    c.type = type;
    std::optional<CommandAck> ack;
    ocu_[i]->SendRequest(kAgent, c, now_,
                         [&](protocol::RequestOutcome, const protocol::Message* m) {
                           if (m) ack = std::get<CommandAck>(*m);
                         });
    Run(0.1);
    EXPECT_TRUE(ack.has_value());
    return ack.value_or(CommandAck{0, AckResult::kFailed, "no answer"});
  }

  const PeerAddress kAgent{0x7F000001, 47800};
  const PeerAddress kOcu[2] = {{0x7F000001, 50001}, {0x7F000001, 50002}};
  protocol::Key key_;
  Time now_{};
  std::deque<Datagram> wire_;
  bool cut_[2] = {false, false};
  std::unique_ptr<OperatorLink> agent_;
  std::unique_ptr<LinkEndpoint> ocu_[2];
  RecordingHandler handler_;
  std::vector<std::string> events_;
};

TEST_F(OperatorLinkTest, CommandsNeedTheLease) {
  Run(0.3);
  CommandAck ack = Send(0, CommandType::kHold);
  EXPECT_EQ(ack.result, AckResult::kRefused);
  EXPECT_EQ(ack.reason, "hold refused: watch only (take control first)");
  EXPECT_TRUE(handler_.executed.empty());
  EXPECT_EQ(Send(0, CommandType::kTakeControl).result, AckResult::kAccepted);
  EXPECT_EQ(agent_->controller(), kOcu[0]);
  EXPECT_EQ(Send(0, CommandType::kHold).result, AckResult::kAccepted);
  EXPECT_EQ(handler_.executed, std::vector<CommandType>{CommandType::kHold});
  Run(0.2);
  EXPECT_TRUE(ocu_[0]->Status(kAgent)->peer_says_we_have_control);
  EXPECT_FALSE(ocu_[1]->Status(kAgent)->peer_says_we_have_control);
}

TEST_F(OperatorLinkTest, ASecondOcuCanWatchButNotTakeAHeldLease) {
  Run(0.3);
  ASSERT_EQ(Send(0, CommandType::kTakeControl).result, AckResult::kAccepted);
  const CommandAck refused = Send(1, CommandType::kTakeControl);
  EXPECT_EQ(refused.result, AckResult::kRefused);
  EXPECT_NE(refused.reason.find("control is held by 127.0.0.1:50001"), std::string::npos)
      << refused.reason;
  EXPECT_EQ(Send(1, CommandType::kLand).result, AckResult::kRefused);
  EXPECT_TRUE(handler_.executed.empty());
  // The watcher still gets the events.
  Run(0.2);
  EXPECT_GE(std::count(events_.begin(), events_.end(), "control taken by 127.0.0.1:50001"), 2);
}

TEST_F(OperatorLinkTest, LostControllerTriggersTheFailsafeOnceAndFreesTheLease) {
  Run(0.3);
  ASSERT_EQ(Send(0, CommandType::kTakeControl).result, AckResult::kAccepted);
  cut_[0] = true;
  Run(0.9);
  EXPECT_EQ(handler_.lost, 0);
  Run(0.3);  // lost_after_s = 1.0 since the last datagram
  EXPECT_EQ(handler_.lost, 1);
  EXPECT_TRUE(agent_->controller_lost());
  Run(1.0);
  EXPECT_EQ(handler_.lost, 1);
  // Another OCU may now take control of the vehicle.
  EXPECT_EQ(Send(1, CommandType::kTakeControl).result, AckResult::kAccepted);
  EXPECT_EQ(agent_->controller(), kOcu[1]);
}

TEST_F(OperatorLinkTest, ControllerRegainedIsAnnounced) {
  Run(0.3);
  ASSERT_EQ(Send(0, CommandType::kTakeControl).result, AckResult::kAccepted);
  cut_[0] = true;
  Run(1.5);
  cut_[0] = false;
  Run(0.5);
  EXPECT_FALSE(agent_->controller_lost());
  EXPECT_EQ(agent_->controller(), kOcu[0]);
  bool regained = false;
  for (const auto& r : agent_->records()) regained |= r.text.find("regained") != std::string::npos;
  EXPECT_TRUE(regained);
}

TEST_F(OperatorLinkTest, AnOlderMotionCommandArrivingLateIsRefused) {
  Run(0.3);
  ASSERT_EQ(Send(0, CommandType::kTakeControl).result, AckResult::kAccepted);
  std::optional<CommandAck> velocity_ack, hold_ack;
  Command velocity;
  velocity.type = CommandType::kVelocity;
  Command hold;
  hold.type = CommandType::kHold;
  const size_t queued = wire_.size();
  ocu_[0]->SendRequest(kAgent, velocity, now_,
                       [&](protocol::RequestOutcome, const protocol::Message* m) {
                         if (m) velocity_ack = std::get<CommandAck>(*m);
                       });
  ocu_[0]->SendRequest(kAgent, hold, now_,
                       [&](protocol::RequestOutcome, const protocol::Message* m) {
                         if (m) hold_ack = std::get<CommandAck>(*m);
                       });
  ASSERT_EQ(wire_.size(), queued + 2);
  std::swap(wire_[queued], wire_[queued + 1]);  // the network reorders them: hold first
  Run(0.1);
  ASSERT_TRUE(velocity_ack && hold_ack);
  EXPECT_EQ(hold_ack->result, AckResult::kAccepted);
  EXPECT_EQ(velocity_ack->result, AckResult::kRefused);
  EXPECT_EQ(velocity_ack->reason, "velocity refused: superseded by a newer command");
  EXPECT_EQ(handler_.executed, std::vector<CommandType>{CommandType::kHold});
}

TEST_F(OperatorLinkTest, ParameterChangesNeedTheLease) {
  Run(0.3);
  protocol::ParamSet set;
  set.name = "control.max_speed_mps";
  set.value = 0.5;
  std::optional<CommandAck> ack;
  ocu_[1]->SendRequest(kAgent, set, now_,
                       [&](protocol::RequestOutcome, const protocol::Message* m) {
                         if (m) ack = std::get<CommandAck>(*m);
                       });
  Run(0.1);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->result, AckResult::kRefused);
  EXPECT_TRUE(handler_.set.empty());
}

// The inspector's OCU selects the AOI and records without the control lease (the camera does not
// move the vehicle); the handler's refusal reaches it as the ack's reason.
TEST_F(OperatorLinkTest, CameraRequestsNeedNoLeaseAndCarryTheRefusal) {
  Run(0.3);
  ASSERT_EQ(Send(0, CommandType::kTakeControl).result, AckResult::kAccepted);
  auto send = [&](protocol::CameraCommandType type) {
    protocol::CameraCommand c;
    c.type = type;
    std::optional<CommandAck> ack;
    ocu_[1]->SendRequest(kAgent, c, now_,
                         [&](protocol::RequestOutcome, const protocol::Message* m) {
                           if (m) ack = std::get<CommandAck>(*m);
                         });
    Run(0.1);
    return ack.value_or(CommandAck{0, AckResult::kFailed, "no answer"});
  };
  EXPECT_EQ(send(protocol::CameraCommandType::kStartRecording).result, AckResult::kAccepted);
  const CommandAck refused = send(protocol::CameraCommandType::kSelectAoi);
  EXPECT_EQ(refused.result, AckResult::kRefused);
  EXPECT_EQ(refused.reason, "no map points inside the rectangle");
  EXPECT_EQ(handler_.camera,
            (std::vector<protocol::CameraCommandType>{protocol::CameraCommandType::kStartRecording,
                                                      protocol::CameraCommandType::kSelectAoi}));
}

}  // namespace
}  // namespace kestrel::agent::link
