#include "povstream/config/endpoint.hpp"

#include <array>

#include "excerpt.hpp"

namespace povstream::config {

bool is_zmq_transport(std::string_view name) {
  static constexpr std::array<std::string_view, 8> kTransports = {"tcp",  "ipc", "inproc", "pgm",
                                                                  "epgm", "ws",  "wss",    "vmci"};
  for (std::string_view t : kTransports)
    if (name == t) return true;
  return false;
}

Endpoint normalize_endpoint(std::string_view value) {
  const std::string quoted = "'" + detail::excerpt(value) + "'";
  const std::size_t colon = value.find(':');
  if (colon == std::string_view::npos || !is_zmq_transport(value.substr(0, colon)))
    return {"", quoted + " is not a ZeroMQ endpoint"};
  const std::string_view transport = value.substr(0, colon);
  std::string_view address = value.substr(colon + 1);
  if (address.substr(0, 2) == "//") address.remove_prefix(2);
  if (address.empty()) return {"", quoted + " has no address after '" + std::string(transport) + ":'"};
  if (address.find_first_of(" \t\r\n") != std::string_view::npos)
    return {"", quoted + " has a blank in its address"};
  return {std::string(transport) + "://" + std::string(address), ""};
}

}  // namespace povstream::config
