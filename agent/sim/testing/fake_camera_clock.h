#pragma once
// Drives the twin's Aravis camera bridge in tests: a hovering body published at a sim clock that
// runs at 5× real time on its own thread, as the twin would publish it.

#include <atomic>
#include <chrono>
#include <thread>

#include "agent/sim/aravis_fake_camera.h"
#include "shared/time/time.h"

namespace kestrel::agent::sim::testing {

// Returns a body hovering 1 m above the origin at time t.
inline BodyState Hover(Time t) {
  BodyState b;
  b.time = t;
  b.position_world = Eigen::Vector3d(0, 0, 1);
  return b;
}

class SimClock {
 public:
  explicit SimClock(AravisFakeCamera* bridge) : bridge_(bridge) {
    bridge_->Update(Hover(Time{}));
    thread_ = std::thread([this] {
      while (!stop_) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        const Time t = now_.load() + Seconds(0.005);
        bridge_->Update(Hover(t));
        now_ = t;
      }
    });
  }
  ~SimClock() {
    stop_ = true;
    thread_.join();
  }
  SimClock(const SimClock&) = delete;
  SimClock& operator=(const SimClock&) = delete;

  // Returns the sim time published last.
  Time now() const { return now_; }

 private:
  AravisFakeCamera* bridge_;
  std::atomic<bool> stop_{false};
  std::atomic<Time> now_{Time{}};
  std::thread thread_;
};

}  // namespace kestrel::agent::sim::testing
