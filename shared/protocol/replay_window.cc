#include "shared/protocol/replay_window.h"

namespace kestrel::protocol {

bool ReplayWindow::Check(uint64_t sequence) const {
  if (sequence == 0) return false;
  if (sequence > highest_) return true;
  const uint64_t age = highest_ - sequence;
  if (age >= kWindowSize) return false;
  return !seen_[age];
}

void ReplayWindow::Accept(uint64_t sequence) {
  if (sequence > highest_) {
    const uint64_t shift = sequence - highest_;
    seen_ = shift >= kWindowSize ? std::bitset<kWindowSize>() : seen_ << shift;
    highest_ = sequence;
    seen_[0] = true;
  } else {
    seen_[highest_ - sequence] = true;
  }
}

}  // namespace kestrel::protocol
