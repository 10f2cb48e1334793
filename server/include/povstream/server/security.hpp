#pragma once
// Who may send to `povstream serve` (docs/RELIABILITY.md, "Security: who may send"). The server's ROUTER
// is a ZeroMQ CURVE server when it has a key: every connection is encrypted and authenticated, and a
// ZAP handler (ZeroMQ RFC 27) admits only the clients whose public key is in the allow-list. Without a
// key the stream is plaintext and open to anyone who can reach the endpoint, so that is allowed on
// loopback (and ipc://) only, or when asked for explicitly (--insecure).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>
#include <zmq.hpp>

namespace povstream::server {

struct CurveOptions {
  std::string secret_key, public_key;  // Z85; empty: plaintext
  struct Client {
    std::string key;  // Z85 public key
    std::string comment;
  };
  std::vector<Client> allowed;       // the allow-list
  std::string key_file, allow_file;  // where they came from (log lines)
  bool enabled() const { return !secret_key.empty(); }
};

// True for endpoints only this machine can reach: tcp:// on 127.0.0.0/8, ::1 or localhost, and ipc://.
bool is_loopback(const std::string& endpoint);

// Reads --key and --allow (both or neither); throws config::KeyFileError naming the file and line, and
// std::invalid_argument when the pair is incomplete or the key pair does not match.
CurveOptions load_curve(const std::string& key_file, const std::string& allow_file);

// Empty if binding `endpoint` with these options is allowed, else what to do (the text of exit 2).
std::string bind_problem(const std::string& endpoint, const CurveOptions& curve, bool insecure);

// Whether this libzmq has CURVE (libsodium or its own tweetnacl).
bool has_curve();

// A new key pair {public, secret} in Z85 (zmq_curve_keypair). Throws std::runtime_error without CURVE.
std::pair<std::string, std::string> new_key_pair();
// A new key pair whose public key can stand in a parameter file: without "//" or "/*", which waLBerla's
// reader cuts even inside quotes (about one key in a hundred has one; the key space stays practically as
// large). What `povstream keygen` writes.
std::pair<std::string, std::string> new_parameter_file_key_pair();
// The public key of a Z85 secret key (zmq_curve_public); empty if it is not one.
std::string public_of(const std::string& secret_z85);

// The ZAP handler of one server and what it refused. Made before the ROUTER binds and kept until it is
// closed: a handshake without a ZAP handler would be admitted.
class CurveGuard {
 public:
  struct Counts {
    std::uint64_t refused = 0;        // connections refused (unknown key, no CURVE, wrong server key)
    std::uint64_t refused_peers = 0;  // distinct (address, key) pairs among them
    std::uint64_t admitted = 0;       // handshakes the allow-list admitted
  };
  virtual ~CurveGuard() = default;
  virtual Counts counts() const = 0;
};

// Plaintext (options not enabled): nullptr, and the router is left alone. Otherwise makes `router` a
// CURVE server with the server's key, binds the ZAP handler in `ctx` and watches the router's handshake
// failures. Call before router.bind(); keep the result alive while the router is open.
std::unique_ptr<CurveGuard> secure(zmq::context_t& ctx, zmq::socket_t& router, const CurveOptions& options);

}  // namespace povstream::server
