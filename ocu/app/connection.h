#pragma once
// Where the OCU connects and with which key: shared by the command line and the connect dialog.

#include <QString>
#include <cstdint>

#include "ocu/model/link_client.h"

namespace kestrel::ocu::app {

inline constexpr const char* kDefaultHost = "127.0.0.1";
inline constexpr uint16_t kDefaultPort = 47800;

struct ConnectionSettings {
  QString host = QString::fromLatin1(kDefaultHost);
  uint16_t port = kDefaultPort;
  QString key_path;
  bool watch_only = false;  // connect without asking for the control lease
};

// Checks settings without connecting: the host must be an IPv4 address (or localhost) and the key
// file must load. Returns an empty string when they are usable, otherwise what is wrong.
QString ValidateConnection(const ConnectionSettings& settings);

// Loads the key and connects link to the agent in settings; returns false with *error set when
// the host, the key or the local socket is unusable.
bool ConnectLink(model::LinkClient* link, const ConnectionSettings& settings, QString* error);

}  // namespace kestrel::ocu::app
