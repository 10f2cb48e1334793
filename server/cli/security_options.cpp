#include "security_options.hpp"

#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "povstream/config/curve_keys.hpp"

namespace povstream::cli {

void add_security_options(CLI::App* sub, SecurityCli& s) {
  sub->add_option("--key", s.key_file,
                  "the server's key file (SERVER.key from `povstream keygen --out SERVER`): the stream is "
                  "ZeroMQ CURVE, encrypted, and only clients in --allow may send; required to listen on a "
                  "non-loopback address");
  sub->add_option("--allow", s.allow_file,
                  "the clients that may send: one Z85 public key per line (each client's PREFIX.pub; '#' "
                  "starts a comment); goes with --key");
  sub->add_flag("--insecure", s.insecure,
                "listen on a non-loopback address without CURVE: plaintext, and anyone who can reach the "
                "port may send (a warning is logged)");
}

server::CurveOptions finish_security_options(const SecurityCli& s, const std::string& listen) {
  server::CurveOptions c;
  try {
    c = server::load_curve(s.key_file, s.allow_file);
  } catch (const config::KeyFileError& e) {
    throw UsageError(e.what());
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (const std::string why = server::bind_problem(listen, c, s.insecure); !why.empty())
    throw UsageError(why);
  if (c.enabled())
    spdlog::info("CURVE: server key {} (public {}), {} client key(s) allowed from {}", c.key_file,
                 c.public_key, c.allowed.size(), c.allow_file);
  else if (s.insecure && !server::is_loopback(listen))
    spdlog::warn("--insecure: {} is plaintext and not loopback: anyone who can reach it may send frames",
                 listen);
  return c;
}

}  // namespace povstream::cli
