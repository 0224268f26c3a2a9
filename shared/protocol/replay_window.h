#pragma once
// Sliding-window replay protection over 64-bit sequence numbers (as in IPsec, RFC 4303 §3.4.3).

#include <bitset>
#include <cstdint>

namespace kestrel::protocol {

class ReplayWindow {
 public:
  static constexpr uint64_t kWindowSize = 256;

  // Returns true when sequence was not seen and is not older than the window; does not record it.
  bool Check(uint64_t sequence) const;
  // Records sequence as seen (call only after the datagram authenticated and Check passed).
  void Accept(uint64_t sequence);
  uint64_t highest() const { return highest_; }

 private:
  uint64_t highest_ = 0;  // sequences start at 1; 0 means nothing seen yet
  std::bitset<kWindowSize> seen_;  // bit i: highest_ - i was seen
};

}  // namespace kestrel::protocol
