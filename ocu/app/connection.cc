#include "ocu/app/connection.h"

#include "shared/protocol/key_file.h"
#include "shared/protocol/peer_address.h"

namespace kestrel::ocu::app {
namespace {

QString Load(const ConnectionSettings& s, model::VehicleLinkOptions* options, protocol::Key* key) {
  if (s.port == 0) return QStringLiteral("port must be between 1 and 65535");
  const std::optional<protocol::PeerAddress> agent =
      protocol::PeerAddress::Parse(s.host.toStdString(), s.port);
  if (!agent) return QStringLiteral("host '%1' is not an IPv4 address").arg(s.host);
  if (s.key_path.isEmpty()) return QStringLiteral("no key file given");
  const std::string why = protocol::LoadKeyFile(s.key_path.toStdString(), key);
  if (!why.empty()) return QString::fromStdString(why);
  options->agent = *agent;
  return QString();
}

}  // namespace

QString ValidateConnection(const ConnectionSettings& settings) {
  model::VehicleLinkOptions options;
  protocol::Key key;
  return Load(settings, &options, &key);
}

bool ConnectLink(model::LinkClient* link, const ConnectionSettings& settings, QString* error) {
  model::VehicleLinkOptions options;
  protocol::Key key;
  QString why = Load(settings, &options, &key);
  if (why.isEmpty() && !link->Connect(options, key, &why) && why.isEmpty())
    why = QStringLiteral("cannot open the link");
  if (error) *error = why;
  return why.isEmpty();
}

}  // namespace kestrel::ocu::app
