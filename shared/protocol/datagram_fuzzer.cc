// libFuzzer target for everything that reads bytes off the wire: OpenDatagram with a fixed key,
// then the input itself as a decrypted payload (DecodeMessage, ParseFragment), since random bytes
// never authenticate. Traps when a decoded message does not re-encode to exactly its input.
//   datagram_fuzzer -max_total_time=60 CORPUS_DIR

#include <cstddef>
#include <cstdint>
#include <vector>

#include "shared/protocol/catalog.h"
#include "shared/protocol/datagram.h"
#include "shared/protocol/fragmenter.h"

namespace {

using kestrel::protocol::Key;

const Key& FuzzKey() {
  static const Key key = [] {
    Key k;
    for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(i);
    return k;
  }();
  return key;
}

void CheckDecode(const uint8_t* data, size_t size) {
  using namespace kestrel::protocol;
  const DecodeResult r = DecodeMessage(data, size);
  if (r.error != DecodeError::kNone) return;
  std::vector<uint8_t> again;
  EncodeMessage(r.message, &again);
  if (again.size() != size || !std::equal(again.begin(), again.end(), data)) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace kestrel::protocol;
  for (Direction d : {Direction::kOcuToAgent, Direction::kAgentToOcu}) {
    RejectReason reason{};
    if (auto opened = OpenDatagram(FuzzKey(), d, data, size, &reason)) {
      CheckDecode(opened->payload.data(), opened->payload.size());
    }
  }
  CheckDecode(data, size);
  if (auto f = ParseFragment(data, size)) {
    if (f->index >= f->count || f->total_bytes > kMaxObjectBytes) __builtin_trap();
  }
  // Sealed and opened again, the input must come back unchanged.
  if (size >= kMinPayloadBytes) {
    DatagramHeader h;
    h.session_id = 1;
    h.sequence = 1;
    const std::vector<uint8_t> sealed = SealDatagram(FuzzKey(), h, data, size);
    RejectReason reason{};
    auto opened = OpenDatagram(FuzzKey(), h.direction, sealed.data(), sealed.size(), &reason);
    if (!opened || opened->payload != std::vector<uint8_t>(data, data + size)) __builtin_trap();
  }
  return 0;
}
