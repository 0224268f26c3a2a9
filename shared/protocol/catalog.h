#pragma once
// The one declarative message catalog. Adding a message is one line here plus its struct in
// messages.h: the id, the channel and the delivery kind follow from this table everywhere.

#include <cstdint>
#include <variant>
#include <vector>

#include "shared/protocol/messages.h"
#include "shared/protocol/wire.h"

namespace kestrel::protocol {

// Channels by priority. CONTROL is acknowledged and retried, TELEMETRY is latest-wins, BULK is
// fragmented and dropped when late.
enum class Channel : uint8_t { kControl = 0, kTelemetry = 1, kBulk = 2 };
inline constexpr int kChannelCount = 3;
const char* ToString(Channel c);

// How the link delivers a message: plain (fire and forget), request (retransmitted until a
// response with the same command_id arrives; executed once), response (ends a request).
enum class Delivery : uint8_t { kPlain, kRequest, kResponse };

//        struct       id  channel     delivery
#define KESTREL_MESSAGE_CATALOG(X)             \
  X(Heartbeat, 1, kTelemetry, kPlain)          \
  X(LinkStats, 2, kTelemetry, kPlain)          \
  X(Telemetry, 3, kTelemetry, kPlain)          \
  X(LaserScan, 4, kBulk, kPlain)               \
  X(LocalizationStatus, 5, kTelemetry, kPlain) \
  X(CollisionStatus, 6, kTelemetry, kPlain)    \
  X(VideoFrame, 7, kBulk, kPlain)              \
  X(CameraStatus, 8, kTelemetry, kPlain)       \
  X(MapUpdate, 9, kBulk, kPlain)               \
  X(Command, 16, kControl, kRequest)           \
  X(CommandAck, 17, kControl, kResponse)       \
  X(Event, 18, kControl, kRequest)             \
  X(ParamGet, 19, kControl, kRequest)          \
  X(ParamList, 20, kControl, kResponse)        \
  X(ParamSet, 21, kControl, kRequest)          \
  X(CameraCommand, 22, kControl, kRequest)

enum class MessageId : uint16_t {
#define KESTREL_ID(name, id, channel, delivery) k##name = id,
  KESTREL_MESSAGE_CATALOG(KESTREL_ID)
#undef KESTREL_ID
};

#define KESTREL_TYPE(name, id, channel, delivery) name,
using Message = std::variant<KESTREL_MESSAGE_CATALOG(KESTREL_TYPE) std::monostate>;
#undef KESTREL_TYPE

template <class T>
struct MessageTraits;
#define KESTREL_TRAITS(name, msg_id, msg_channel, msg_delivery)   \
  template <>                                                     \
  struct MessageTraits<name> {                                    \
    static constexpr MessageId kId = MessageId::k##name;          \
    static constexpr Channel kChannel = Channel::msg_channel;     \
    static constexpr Delivery kDelivery = Delivery::msg_delivery; \
    static constexpr const char* kName = #name;                   \
  };
KESTREL_MESSAGE_CATALOG(KESTREL_TRAITS)
#undef KESTREL_TRAITS

// Facts about a message id from the catalog; nothing when the id is unknown.
struct MessageInfo {
  MessageId id;
  Channel channel;
  Delivery delivery;
  const char* name;
};
const MessageInfo* FindMessageInfo(uint16_t id);

// Returns the catalog entry of a message held in a Message variant (not monostate).
const MessageInfo& InfoOf(const Message& m);

// Appends [u16 message id][fields] for the message to out.
void EncodeMessage(const Message& m, std::vector<uint8_t>* out);

// Result of decoding one message payload.
struct DecodeResult {
  Message message = std::monostate{};  // monostate on failure (a bare Message would be a Heartbeat)
  DecodeError error = DecodeError::kNone;
  bool unknown_id = false;
};

// Decodes a payload that must hold exactly one message: an unknown id, a short field, a count
// that does not fit, or trailing bytes all fail the whole decode.
DecodeResult DecodeMessage(const uint8_t* data, size_t size);

// The command_id of a request or response, 0 for plain messages.
uint32_t RequestIdOf(const Message& m);
// Sets the command_id of a request or response (no effect on plain messages).
void SetRequestId(Message& m, uint32_t id);

}  // namespace kestrel::protocol
