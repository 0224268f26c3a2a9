#include "shared/protocol/fragmenter.h"

#include <algorithm>

namespace kestrel::protocol {
namespace {

// Every fragment but the last carries exactly this many bytes; both sides derive it the same way.
size_t ChunkBytes(uint32_t total_bytes, uint16_t count) {
  return (static_cast<size_t>(total_bytes) + count - 1) / count;
}

size_t FragmentBytes(uint32_t total_bytes, uint16_t count, uint16_t index) {
  const size_t chunk = ChunkBytes(total_bytes, count);
  const size_t offset = chunk * index;
  return offset >= total_bytes ? 0 : std::min(chunk, total_bytes - offset);
}

}  // namespace

std::vector<std::vector<uint8_t>> SplitIntoFragments(const std::vector<uint8_t>& encoded,
                                                     uint32_t object_id, size_t max_payload_bytes) {
  std::vector<std::vector<uint8_t>> out;
  if (encoded.size() < 2 || encoded.size() > kMaxObjectBytes ||
      max_payload_bytes <= Fragment::kHeaderBytes) {
    return out;
  }
  const size_t max_chunk = max_payload_bytes - Fragment::kHeaderBytes;
  const size_t count = (encoded.size() + max_chunk - 1) / max_chunk;
  if (count > 0xFFFF) return out;
  const auto total = static_cast<uint32_t>(encoded.size());
  uint16_t message_id = 0;
  std::memcpy(&message_id, encoded.data(), 2);
  const size_t chunk = ChunkBytes(total, static_cast<uint16_t>(count));
  for (size_t i = 0; i < count; ++i) {
    std::vector<uint8_t> payload;
    ByteWriter w(&payload);
    w(kFragmentId);
    w(object_id);
    w(message_id);
    w(static_cast<uint16_t>(i));
    w(static_cast<uint16_t>(count));
    w(total);
    const size_t size = FragmentBytes(total, static_cast<uint16_t>(count), static_cast<uint16_t>(i));
    w.PutBytes(encoded.data() + i * chunk, size);
    out.push_back(std::move(payload));
  }
  return out;
}

std::optional<Fragment> ParseFragment(const uint8_t* data, size_t size) {
  ByteReader r(data, size);
  uint16_t id = 0;
  Fragment f;
  r(id);
  r(f.object_id);
  r(f.message_id);
  r(f.index);
  r(f.count);
  r(f.total_bytes);
  if (!r.ok() || id != kFragmentId) return std::nullopt;
  if (f.count == 0 || f.index >= f.count || f.total_bytes < 2 || f.total_bytes > kMaxObjectBytes) {
    return std::nullopt;
  }
  if (ChunkBytes(f.total_bytes, f.count) * (f.count - 1) >= f.total_bytes) return std::nullopt;
  if (r.remaining() != FragmentBytes(f.total_bytes, f.count, f.index)) return std::nullopt;
  f.data.assign(r.cursor(), r.cursor() + r.remaining());
  return f;
}

std::map<uint32_t, Reassembler::Partial>::iterator Reassembler::Drop(
    std::map<uint32_t, Partial>::iterator it) {
  buffered_bytes_ -= it->second.data.size();
  return partials_.erase(it);
}

std::optional<std::vector<uint8_t>> Reassembler::Add(const Fragment& f, Time now, bool* inconsistent) {
  *inconsistent = false;
  if (f.count == 1) {  // nothing to wait for
    ++stats_.completed;
    newest_complete_[f.message_id] = std::max(newest_complete_[f.message_id], f.object_id);
    return f.data;
  }
  auto newest = newest_complete_.find(f.message_id);
  if (newest != newest_complete_.end() && f.object_id <= newest->second) {
    ++stats_.overtaken;  // a late fragment of an object already overtaken: worthless
    return std::nullopt;
  }
  auto it = partials_.find(f.object_id);
  if (it == partials_.end()) {
    // An object that can never fit is refused before it evicts anything.
    if (f.total_bytes > options_.memory_cap_bytes) {
      ++stats_.evicted;
      return std::nullopt;
    }
    // Make room under the memory cap by dropping the oldest objects first.
    while (!partials_.empty() && buffered_bytes_ + f.total_bytes > options_.memory_cap_bytes) {
      ++stats_.evicted;
      Drop(partials_.begin());
    }
    Partial p;
    p.message_id = f.message_id;
    p.count = f.count;
    p.total_bytes = f.total_bytes;
    p.first_seen = now;
    p.data.resize(f.total_bytes);
    p.have.assign(f.count, false);
    buffered_bytes_ += p.data.size();
    it = partials_.emplace(f.object_id, std::move(p)).first;
  }
  Partial& p = it->second;
  if (p.message_id != f.message_id || p.count != f.count || p.total_bytes != f.total_bytes) {
    *inconsistent = true;
    ++stats_.inconsistent;
    return std::nullopt;
  }
  if (p.have[f.index]) return std::nullopt;  // duplicate fragment (the replay window stops most)
  const size_t offset = ChunkBytes(f.total_bytes, f.count) * f.index;
  std::copy(f.data.begin(), f.data.end(), p.data.begin() + static_cast<std::ptrdiff_t>(offset));
  p.have[f.index] = true;
  if (++p.received < p.count) return std::nullopt;

  std::vector<uint8_t> complete = std::move(p.data);
  const uint16_t message_id = p.message_id;
  buffered_bytes_ -= p.total_bytes;
  partials_.erase(it);
  ++stats_.completed;
  newest_complete_[message_id] = f.object_id;
  // Older incomplete objects of the same message are now late: drop them.
  for (auto o = partials_.begin(); o != partials_.end() && o->first < f.object_id;) {
    if (o->second.message_id == message_id) {
      ++stats_.overtaken;
      o = Drop(o);
    } else {
      ++o;
    }
  }
  return complete;
}

void Reassembler::Expire(Time now) {
  const Duration timeout = Seconds(options_.object_timeout_s);
  for (auto it = partials_.begin(); it != partials_.end();) {
    if (now - it->second.first_seen > timeout) {
      ++stats_.timed_out;
      it = Drop(it);
    } else {
      ++it;
    }
  }
}

}  // namespace kestrel::protocol
