#pragma once
// The Ack a rank gets from the server, built and sent in one place whoever answers: a run's Ingest (the
// frames it received, its Bye's answer) or the server itself for a run it does not know (resend: say
// hello again). Sent on the rank's own connection and never waiting: a peer that is gone or does not read
// loses its Ack (the ROUTER drops it), and the ingest thread goes on.
#include <cstdint>
#include <string>
#include <string_view>
#include <zmq.hpp>

#include "povstream.pb.h"

namespace povstream::server {

struct AckContent {
  std::uint64_t frames_received = 0, last_frame = 0;  // the rank's frames delivered so far, the newest
  bool bye = false;                                   // the answer to its Bye: frames_received is final
  bool resend = false;  // the server does not know the run: say hello again (rank 0: and the Config)
  std::string redirect;  // the endpoint of the server process that takes the rank ("": this one)
};

// Ack.server: "povstream serve <version> (protocol <n>)".
const std::string& server_name();

wire::Header make_ack(std::uint64_t run_id, std::uint32_t rank, std::uint64_t instance, const AckContent& a);

// Sends the Ack to the connection whose routing id is `identity`. Returns whether ZeroMQ took it (false:
// the socket refused it or failed; logged at debug level).
bool send_ack(zmq::socket_t& router, std::string_view identity, std::uint64_t run_id, std::uint32_t rank,
              std::uint64_t instance, const AckContent& a);

}  // namespace povstream::server
