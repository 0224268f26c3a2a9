#include "shared/protocol/catalog.h"

#include <type_traits>

namespace kestrel::protocol {
namespace {

#define KESTREL_INFO(name, id, channel, delivery) \
  MessageInfo{MessageId::k##name, Channel::channel, Delivery::delivery, #name},
constexpr MessageInfo kCatalog[] = {KESTREL_MESSAGE_CATALOG(KESTREL_INFO)};
#undef KESTREL_INFO

template <class T>
constexpr bool kHasRequestId = MessageTraits<T>::kDelivery != Delivery::kPlain;

}  // namespace

const char* ToString(Channel c) {
  switch (c) {
    case Channel::kControl: return "control";
    case Channel::kTelemetry: return "telemetry";
    case Channel::kBulk: return "bulk";
  }
  return "unknown";
}

const MessageInfo* FindMessageInfo(uint16_t id) {
  for (const MessageInfo& info : kCatalog) {
    if (static_cast<uint16_t>(info.id) == id) return &info;
  }
  return nullptr;
}

const MessageInfo& InfoOf(const Message& m) {
  static const MessageInfo kNone{MessageId{0}, Channel::kTelemetry, Delivery::kPlain, "none"};
  return std::visit(
      [](const auto& msg) -> const MessageInfo& {
        using T = std::decay_t<decltype(msg)>;
        if constexpr (std::is_same_v<T, std::monostate>) {
          return kNone;
        } else {
          return *FindMessageInfo(static_cast<uint16_t>(MessageTraits<T>::kId));
        }
      },
      m);
}

void EncodeMessage(const Message& m, std::vector<uint8_t>* out) {
  ByteWriter w(out);
  std::visit(
      [&w](const auto& msg) {
        using T = std::decay_t<decltype(msg)>;
        if constexpr (!std::is_same_v<T, std::monostate>) {
          w(static_cast<uint16_t>(MessageTraits<T>::kId));
          T::Fields(msg, w);
        }
      },
      m);
}

DecodeResult DecodeMessage(const uint8_t* data, size_t size) {
  DecodeResult result;
  ByteReader r(data, size);
  uint16_t id = 0;
  r(id);
  if (!r.ok()) {
    result.error = r.error();
    return result;
  }
  auto decode = [&](auto msg) {
    using T = decltype(msg);
    T::Fields(msg, r);
    if (r.ok() && r.remaining() != 0) r.Fail(DecodeError::kBadLength);  // trailing bytes
    if (r.ok()) {
      result.message = std::move(msg);
    } else {
      result.error = r.error();
    }
  };
  switch (static_cast<MessageId>(id)) {
#define KESTREL_CASE(name, msg_id, channel, delivery) \
  case MessageId::k##name:                            \
    decode(name{});                                   \
    return result;
    KESTREL_MESSAGE_CATALOG(KESTREL_CASE)
#undef KESTREL_CASE
  }
  result.unknown_id = true;
  result.error = DecodeError::kBadValue;
  return result;
}

uint32_t RequestIdOf(const Message& m) {
  return std::visit(
      [](const auto& msg) -> uint32_t {
        using T = std::decay_t<decltype(msg)>;
        if constexpr (!std::is_same_v<T, std::monostate>) {
          if constexpr (kHasRequestId<T>) return msg.command_id;
        }
        return 0;
      },
      m);
}

void SetRequestId(Message& m, uint32_t id) {
  std::visit(
      [id](auto& msg) {
        using T = std::decay_t<decltype(msg)>;
        if constexpr (!std::is_same_v<T, std::monostate>) {
          if constexpr (kHasRequestId<T>) msg.command_id = id;
        }
      },
      m);
}

}  // namespace kestrel::protocol
