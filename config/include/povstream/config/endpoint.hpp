#pragma once
// ZeroMQ endpoints as people write them: `tcp:host:5555` or `tcp://host:5555`.
//
// waLBerla cuts every line of a parameter file at its first "//", so an endpoint in a parameter file is
// written without it (`server tcp:render-node:5555;`) and povstream adds it. Command lines and
// environment variables may carry either form; every place that takes an endpoint passes it through
// normalize_endpoint, so both work everywhere.
#include <string>
#include <string_view>

namespace povstream::config {

// The transports ZeroMQ knows: tcp ipc inproc pgm epgm ws wss vmci.
bool is_zmq_transport(std::string_view name);

struct Endpoint {
  std::string endpoint;  // "tcp://host:5555"; "" if the value is not an endpoint
  std::string problem;   // why not (a sentence fragment naming the value), "" if it is one
};

// "tcp:host:5555" -> "tcp://host:5555", "ipc:/tmp/s" -> "ipc:///tmp/s", "inproc:name" ->
// "inproc://name"; a value that already has "TRANSPORT://" is kept. Anything else (no known transport,
// nothing after it) has a problem and no endpoint.
Endpoint normalize_endpoint(std::string_view value);

// What the `server` key and the command-line options say they expect.
inline constexpr const char* kEndpointForms =
    "TRANSPORT:ADDRESS such as tcp:host:5555, ipc:/path or inproc:name (povstream adds the '//'; "
    "transports tcp ipc inproc pgm epgm ws wss vmci)";

}  // namespace povstream::config
