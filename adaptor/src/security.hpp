#pragma once
// This rank's side of CURVE (docs/RELIABILITY.md, "Security: who may send"): the server's public key and
// this client's key pair, from POVSTREAM_SERVER_KEY / POVSTREAM_CLIENT_KEY or else the povray block's
// `server_key` / `client_key`, applied to the socket by the Sender before it connects.
#include <string>

#include "povstream/config/povray_config.hpp"
#include "sender.hpp"

namespace povstream::adaptor {

// Whether this rank is to use CURVE (either key given, in the environment or the povray block).
bool curve_configured(const config::PovrayConfig& cfg);

// The Sender's socket setup: empty (plaintext) when neither key is given. Reads and checks the key file
// now, so that open fails with a clear message (AdaptorError, tagged with `rank`) instead of the
// handshake failing later: one key without the other, a key that is not Z85, a missing or malformed
// key file (file:line), a libzmq without CURVE. A relative client_key of the povray block is relative to
// the parameter file's directory; one from the environment to the working directory.
Sender::SocketSetup curve_setup(const config::PovrayConfig& cfg, const std::string& parameter_file, int rank);

// What close says when no handshake succeeded and the socket's monitor saw one fail (`event` a
// ZMQ_EVENT_HANDSHAKE_FAILED_*, `value` its status or protocol error); "" if nothing is known.
std::string handshake_failure(int event, int value, bool curve);

}  // namespace povstream::adaptor
