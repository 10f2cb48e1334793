#include "security.hpp"

#include <cstdlib>
#include <filesystem>

#include "log.hpp"
#include "povstream/adaptor.hpp"
#include "povstream/config/curve_keys.hpp"

namespace povstream::adaptor {
namespace {

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

}  // namespace

bool curve_configured(const config::PovrayConfig& cfg) {
  return !env("POVSTREAM_SERVER_KEY").empty() || !env("POVSTREAM_CLIENT_KEY").empty() ||
         !cfg.server_key.empty() || !cfg.client_key.empty();
}

Sender::SocketSetup curve_setup(const config::PovrayConfig& cfg, const std::string& parameter_file,
                                int rank) {
  auto fail = [rank](const std::string& why) { return AdaptorError(tag(rank) + " open: " + why); };
  std::string server_key = env("POVSTREAM_SERVER_KEY"), client_key = env("POVSTREAM_CLIENT_KEY");
  const std::string server_from = server_key.empty() ? cfg.server_key_where.str() + ": server_key"
                                                     : std::string("POVSTREAM_SERVER_KEY"),
                    client_from = client_key.empty() ? cfg.client_key_where.str() + ": client_key"
                                                     : std::string("POVSTREAM_CLIENT_KEY");
  if (server_key.empty()) server_key = cfg.server_key;
  if (client_key.empty() && !cfg.client_key.empty()) {
    std::filesystem::path p(cfg.client_key);
    if (p.is_relative()) p = std::filesystem::path(parameter_file).parent_path() / p;
    client_key = p.string();
  }
  if (server_key.empty() && client_key.empty()) return {};
  if (server_key.empty())
    throw fail(client_from +
               " is given but not the server's public key: add `server_key \"KEY\";` to the "
               "povray block or set POVSTREAM_SERVER_KEY (the key in the server's PREFIX.pub)");
  if (client_key.empty())
    throw fail(server_from +
               " is given but not this client's key file: add `client_key FILE;` to the povray "
               "block or set POVSTREAM_CLIENT_KEY (PREFIX.key from povstream keygen)");
  if (const std::string why = config::z85_key_problem(server_key); !why.empty())
    throw fail(server_from + " is not a CURVE public key: it " + why +
               " (the first word of the server's PREFIX.pub)");
  if (!zmq_has("curve"))
    throw fail("CURVE keys are given but this libzmq was built without CURVE (libsodium)");
  config::KeyFile k;
  try {
    k = config::read_key_file(client_key);
  } catch (const config::KeyFileError& e) {
    throw fail(std::string("client key (") + client_from + "): " + e.what());
  }
  char pub[41] = {0};
  if (zmq_curve_public(pub, k.secret_key.c_str()) != 0)
    throw fail(client_key + ": the secret key is not a CURVE key");
  if (!k.public_key.empty() && k.public_key != pub)
    throw fail(
        client_key + ":" + std::to_string(k.public_line) +
        ": public-key does not belong to the secret-key of this file (edited, or lines of two key pairs)");
  if (rank == 0)
    for (const auto& w : k.warnings) log_warning(rank, w);
  return [server_key, public_key = std::string(pub), secret_key = k.secret_key](zmq::socket_t& s) {
    s.set(zmq::sockopt::curve_serverkey, server_key);
    s.set(zmq::sockopt::curve_publickey, public_key);
    s.set(zmq::sockopt::curve_secretkey, secret_key);
  };
}

std::string handshake_failure(int event, int value, bool curve) {
  if (event == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH)
    return "the server refused this rank's key (ZAP status " + std::to_string(value) +
           "): its public key is not in the server's --allow list";
  if (event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL && value == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH)
    return curve ? "the server does not use CURVE (it runs without --key) but this rank has server_key and "
                   "client_key"
                 : "the server requires CURVE (serve --key): give this rank server_key and client_key";
  if (event == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL && value == ZMQ_PROTOCOL_ERROR_ZMTP_CRYPTOGRAPHIC)
    return "the CURVE handshake did not decrypt: is server_key that server's public key?";
  // A peer that hangs up during a plaintext handshake may be any ZeroMQ socket but a ROUTER, or a server
  // that requires CURVE: the caller says both (it cannot tell them apart).
  if (event == ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL && curve)
    return "the server closed the connection during the CURVE handshake: is server_key that server's public "
           "key?";
  return "";
}

}  // namespace povstream::adaptor
