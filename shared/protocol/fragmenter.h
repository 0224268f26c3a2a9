#pragma once
// Splits encoded messages larger than one datagram into fragments and reassembles them, with a
// per-object timeout and a memory cap. An object overtaken by a newer complete object of the same
// message id is dropped: bulk data that arrives late is worthless.

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "shared/protocol/wire.h"
#include "shared/time/time.h"

namespace kestrel::protocol {

// Payload of one fragment, inside the encrypted datagram after the reserved message id kFragmentId.
struct Fragment {
  uint32_t object_id = 0;
  uint16_t message_id = 0;   // the id of the whole message, for dropping overtaken objects
  uint16_t index = 0;
  uint16_t count = 0;
  uint32_t total_bytes = 0;  // size of the whole encoded message
  std::vector<uint8_t> data;

  static constexpr size_t kHeaderBytes = 2 + 4 + 2 + 2 + 2 + 4;  // including the fragment id
};

// Reserved payload id of a fragment; outside the catalog.
inline constexpr uint16_t kFragmentId = 0xFF00;
inline constexpr uint32_t kMaxObjectBytes = 16u << 20;

// Splits one encoded message into fragment payloads of at most max_payload_bytes each.
std::vector<std::vector<uint8_t>> SplitIntoFragments(const std::vector<uint8_t>& encoded,
                                                     uint32_t object_id, size_t max_payload_bytes);

// Parses a fragment payload (starting with kFragmentId); nothing when inconsistent.
std::optional<Fragment> ParseFragment(const uint8_t* data, size_t size);

struct ReassemblyOptions {
  double object_timeout_s = 1.0;         // an object not complete by then is dropped
  size_t memory_cap_bytes = 64u << 20;   // incomplete objects beyond this drop the oldest
};

struct ReassemblyStats {
  uint64_t completed = 0;
  uint64_t timed_out = 0;
  uint64_t overtaken = 0;       // dropped because a newer object of the same message completed
  uint64_t evicted = 0;         // dropped to stay under the memory cap
  uint64_t inconsistent = 0;    // fragments that disagree with their object
};

// Reassembles fragments from one peer session.
class Reassembler {
 public:
  explicit Reassembler(const ReassemblyOptions& options) : options_(options) {}

  // Adds a fragment; returns the complete encoded message when this fragment finished one.
  // Sets *inconsistent when the fragment disagrees with earlier fragments of its object.
  std::optional<std::vector<uint8_t>> Add(const Fragment& fragment, Time now, bool* inconsistent);

  // Drops objects older than the timeout.
  void Expire(Time now);

  const ReassemblyStats& stats() const { return stats_; }
  size_t buffered_bytes() const { return buffered_bytes_; }

 private:
  struct Partial {
    uint16_t message_id = 0;
    uint16_t count = 0;
    uint32_t total_bytes = 0;
    uint16_t received = 0;
    Time first_seen{};
    std::vector<uint8_t> data;
    std::vector<bool> have;
  };
  // Forgets a partial object; returns the iterator after it.
  std::map<uint32_t, Partial>::iterator Drop(std::map<uint32_t, Partial>::iterator it);

  const ReassemblyOptions options_;
  std::map<uint32_t, Partial> partials_;          // by object id (ascending: oldest first)
  std::map<uint16_t, uint32_t> newest_complete_;  // message id -> newest completed object id
  size_t buffered_bytes_ = 0;
  ReassemblyStats stats_;
};

}  // namespace kestrel::protocol
