#include "povstream/server/security.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>

#include <atomic>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <unordered_map>
#include <zmq_addon.hpp>

#include "povstream/config/curve_keys.hpp"

namespace povstream::server {
namespace {

constexpr const char* kZapEndpoint = "inproc://zeromq.zap.01";  // fixed by ZeroMQ (RFC 27)
constexpr const char* kZapDomain = "povstream";

// Log volume against a client that keeps reconnecting (ZeroMQ retries every 100 ms) or a scan of many
// addresses: a peer's refusals are logged the 1st, 10th, 100th... time, and of the distinct peers the
// first kPeersLogged in full, then every 100th. Every refusal is counted (the summary line has them).
constexpr std::uint64_t kPeersLogged = 20;
constexpr std::size_t kPeersTracked = 4096;  // distinct peers remembered; then the memory starts afresh

bool power_of_ten(std::uint64_t n) {
  while (n >= 10 && n % 10 == 0) n /= 10;
  return n == 1;
}

// The address of an accepted connection, best effort: the monitor reports the descriptor, and a peer
// refused at once (no CURVE) may be gone (its descriptor closed or even reused) when the event is read.
std::string peer_of(int fd) {
  sockaddr_storage sa{};
  socklen_t len = sizeof sa;
  if (getpeername(fd, reinterpret_cast<sockaddr*>(&sa), &len) != 0) return "";
  char ip[INET6_ADDRSTRLEN] = {0};
  if (sa.ss_family == AF_INET) {
    const auto* a = reinterpret_cast<const sockaddr_in*>(&sa);
    inet_ntop(AF_INET, &a->sin_addr, ip, sizeof ip);
    return std::string(ip) + ":" + std::to_string(ntohs(a->sin_port));
  }
  if (sa.ss_family == AF_INET6) {
    const auto* a = reinterpret_cast<const sockaddr_in6*>(&sa);
    inet_ntop(AF_INET6, &a->sin6_addr, ip, sizeof ip);
    return "[" + std::string(ip) + "]:" + std::to_string(ntohs(a->sin6_port));
  }
  return "";
}

std::string without_port(const std::string& addr) {
  if (addr.empty() || addr.front() == '[') return addr.substr(0, addr.find(']') + 1);
  return addr.substr(0, addr.rfind(':'));
}

// A handshake the peer broke off (ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL): a plaintext client that saw this
// server's CURVE greeting first, a port scan, a client that gave up.
constexpr int kClosedEarly = -1;

std::string protocol_failure(int code) {
  switch (code) {
    case kClosedEarly:
      return "it closed the connection during the handshake (a plaintext client, or not a ZeroMQ peer)";
    case ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH:
      return "it does not use CURVE (a plaintext client: no server_key and client_key in its povray block "
             "or environment)";
    case ZMQ_PROTOCOL_ERROR_ZMTP_CRYPTOGRAPHIC:
      return "its CURVE handshake does not decrypt (its server_key is not this server's public key)";
    default: {
      char hex[16];
      std::snprintf(hex, sizeof hex, "0x%x", static_cast<unsigned>(code));
      return std::string("a ZeroMQ protocol error in the handshake (") + hex + "): not a povstream client";
    }
  }
}

class Zap final : public CurveGuard {
 public:
  Zap(zmq::context_t& ctx, zmq::socket_t& router, const CurveOptions& o)
      : router_(router),
        allow_file_(o.allow_file),
        rep_(ctx, zmq::socket_type::rep),
        monitor_(ctx, zmq::socket_type::pair),
        stop_rx_(ctx, zmq::socket_type::pair),
        stop_tx_(ctx, zmq::socket_type::pair) {
    for (const auto& c : o.allowed) allowed_.emplace(c.key, c.comment);
    rep_.set(zmq::sockopt::linger, 0);
    try {
      rep_.bind(kZapEndpoint);
    } catch (const zmq::error_t& e) {
      throw std::runtime_error(std::string("cannot start the CURVE authentication handler: ") + e.what());
    }
    const std::string tag = std::to_string(reinterpret_cast<std::uintptr_t>(this));
    const std::string mon = "inproc://povstream-curve-monitor-" + tag,
                      stop = "inproc://povstream-curve-stop-" + tag;
    if (zmq_socket_monitor(router_.handle(), mon.c_str(),
                           ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                               ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL) != 0)
      throw std::runtime_error(std::string("cannot watch the socket's handshakes: ") +
                               zmq_strerror(zmq_errno()));
    monitor_.set(zmq::sockopt::linger, 0);
    monitor_.connect(mon);
    stop_rx_.bind(stop);
    stop_tx_.connect(stop);
    router_.set(zmq::sockopt::curve_server, true);
    router_.set(zmq::sockopt::curve_secretkey, o.secret_key);
    // With a domain ZeroMQ asks the handler for every handshake (CURVE asks even without one).
    router_.set(zmq::sockopt::zap_domain, kZapDomain);
    thread_ = std::thread([this] { loop(); });
  }

  ~Zap() override {
    try {
      stop_tx_.send(zmq::str_buffer("stop"), zmq::send_flags::dontwait);
    } catch (const zmq::error_t&) {
    }
    if (thread_.joinable()) thread_.join();
    zmq_socket_monitor(router_.handle(), nullptr, 0);
  }

  Counts counts() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return counts_;
  }

 private:
  // Nothing escapes this thread: without it ZeroMQ would admit handshakes unasked.
  void loop() {
    for (;;) {
      zmq::pollitem_t items[] = {{rep_.handle(), 0, ZMQ_POLLIN, 0},
                                 {monitor_.handle(), 0, ZMQ_POLLIN, 0},
                                 {stop_rx_.handle(), 0, ZMQ_POLLIN, 0}};
      try {
        zmq::poll(items, 3, std::chrono::milliseconds(-1));
        if (items[2].revents & ZMQ_POLLIN) return;
        if (items[0].revents & ZMQ_POLLIN) answer();
        if (items[1].revents & ZMQ_POLLIN) event();
      } catch (const zmq::error_t& e) {
        if (e.num() == ETERM) return;
      } catch (const std::exception& e) {
        spdlog::error("CURVE authentication handler: {}", e.what());
      }
    }
  }

  // One ZAP request (RFC 27): version, request id, domain, address, identity, mechanism, credentials.
  void answer() {
    std::vector<zmq::message_t> req;
    if (!zmq::recv_multipart(rep_, std::back_inserter(req))) return;
    std::string key;
    bool ok = false;
    if (req.size() >= 7 && req[5].to_string_view() == "CURVE" && req[6].size() == 32) {
      char z85[41] = {0};
      zmq_z85_encode(z85, req[6].data<std::uint8_t>(), 32);
      key = z85;
      ok = allowed_.count(key) > 0;
    }
    std::array<zmq::const_buffer, 6> reply{
        zmq::str_buffer("1.0"),
        zmq::buffer(req.size() > 1 ? req[1].data() : nullptr, req.size() > 1 ? req[1].size() : 0),
        ok ? zmq::str_buffer("200") : zmq::str_buffer("400"),
        ok ? zmq::str_buffer("OK") : zmq::str_buffer("key not allowed"),
        zmq::buffer(key),
        zmq::const_buffer()};
    zmq::send_multipart(rep_, reply);
    const std::string address = req.size() > 3 ? req[3].to_string() : "";
    if (ok) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++counts_.admitted;
      const auto it = allowed_.find(key);
      spdlog::debug("admitted a client from {} (key {}{})", address, key,
                    it->second.empty() ? "" : ", " + it->second);
    } else if (req.size() >= 6 && req[5].to_string_view() != "CURVE") {
      refused(address, "", "it did not use CURVE");
    } else {
      refused(address, key,
              "its key is not in the allow-list" + (allow_file_.empty() ? "" : " " + allow_file_));
    }
  }

  // A monitor event: part 0 is a 16-bit event and a 32-bit value, part 1 the socket's endpoint.
  void event() {
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(monitor_, std::back_inserter(parts))) return;
    if (parts.empty() || parts[0].size() < 6) return;
    std::uint16_t ev = 0;
    std::uint32_t value = 0;
    std::memcpy(&ev, parts[0].data(), 2);
    std::memcpy(&value, parts[0].data<std::uint8_t>() + 2, 4);
    const int fd = static_cast<int>(value);
    if (ev == ZMQ_EVENT_ACCEPTED) {
      if (fds_.size() < kPeersTracked) fds_[fd] = peer_of(fd);
    } else if (ev == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL || ev == ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL) {
      // ZeroMQ reports the failure and then, at once on the same I/O thread, the connection's close,
      // which names its descriptor (the server has one I/O thread).
      failure_ = ev == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL ? static_cast<int>(value) : kClosedEarly;
    } else if (ev == ZMQ_EVENT_DISCONNECTED) {
      const auto it = fds_.find(fd);
      const std::string addr = it == fds_.end() ? "" : it->second;
      if (it != fds_.end()) fds_.erase(it);
      if (failure_ != 0) refused(addr, "", protocol_failure(failure_));
      failure_ = 0;
    }
  }

  void refused(const std::string& address, const std::string& key, const std::string& why) {
    std::uint64_t n = 0, distinct = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++counts_.refused;
      if (peers_.size() >= kPeersTracked) peers_.clear();
      n = ++peers_[without_port(address) + " " + key + " " + why];
      if (n == 1) ++counts_.refused_peers;
      distinct = counts_.refused_peers;
    }
    if (!power_of_ten(n)) return;
    if (n == 1 && distinct > kPeersLogged && distinct % 100 != 0) return;
    const std::string from = address.empty() ? "an unknown address" : address;
    spdlog::warn("refused a connection from {}{}: {}{}{}", from,
                 key.empty() ? "" : " (client key " + key + ")", why,
                 n > 1 ? fmt::format(" ({} times so far)", n) : "",
                 n == 1 && distinct == kPeersLogged
                     ? "; further peers are logged every 100th, each peer again at its 10th, 100th... refusal"
                     : "");
  }

  zmq::socket_t& router_;
  std::string allow_file_;
  std::map<std::string, std::string> allowed_;  // key -> comment; read by the handler thread only
  zmq::socket_t rep_, monitor_, stop_rx_, stop_tx_;
  std::unordered_map<int, std::string> fds_;  // accepted descriptor -> peer address (handler thread)
  int failure_ = 0;                           // the protocol failure whose close comes next
  mutable std::mutex mutex_;
  Counts counts_;
  std::unordered_map<std::string, std::uint64_t> peers_;  // "ip key why" -> refusals
  std::thread thread_;
};

// "tcp://HOST:PORT" -> HOST (brackets of an IPv6 address removed); "" if not tcp.
std::string tcp_host(const std::string& endpoint) {
  if (endpoint.rfind("tcp://", 0) != 0) return "";
  std::string rest = endpoint.substr(6);
  const auto colon = rest.rfind(':');
  std::string host = rest.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  return host;
}

}  // namespace

bool is_loopback(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
  const std::string host = tcp_host(endpoint);
  if (host == "localhost" || host == "::1") return true;
  in_addr a{};
  return inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

bool has_curve() {
  return zmq_has("curve") != 0;
}

std::pair<std::string, std::string> new_key_pair() {
  if (!has_curve()) throw std::runtime_error("this libzmq was built without CURVE (libsodium)");
  char pub[41] = {0}, sec[41] = {0};
  if (zmq_curve_keypair(pub, sec) != 0)
    throw std::runtime_error(std::string("zmq_curve_keypair: ") + zmq_strerror(zmq_errno()));
  return {pub, sec};
}

std::pair<std::string, std::string> new_parameter_file_key_pair() {
  auto pair = new_key_pair();
  while (pair.first.find("//") != std::string::npos || pair.first.find("/*") != std::string::npos)
    pair = new_key_pair();
  return pair;
}

std::string public_of(const std::string& secret_z85) {
  if (!config::z85_key_problem(secret_z85).empty()) return "";
  char pub[41] = {0};
  if (zmq_curve_public(pub, secret_z85.c_str()) != 0) return "";
  return pub;
}

CurveOptions load_curve(const std::string& key_file, const std::string& allow_file) {
  CurveOptions c;
  if (key_file.empty() && allow_file.empty()) return c;
  if (allow_file.empty())
    throw std::invalid_argument("--key " + key_file +
                                " needs --allow FILE: the public keys of the clients that may send, one per "
                                "line (each client's PREFIX.pub from povstream keygen)");
  if (key_file.empty())
    throw std::invalid_argument("--allow " + allow_file +
                                " needs --key FILE: the server's own key file (PREFIX.key from povstream "
                                "keygen)");
  if (!has_curve()) throw std::invalid_argument("--key: this libzmq was built without CURVE (libsodium)");
  const config::KeyFile k = config::read_key_file(key_file);
  for (const auto& w : k.warnings) spdlog::warn("{}", w);
  c.public_key = public_of(k.secret_key);
  if (c.public_key.empty()) throw config::KeyFileError(key_file + ": the secret key is not a CURVE key");
  if (!k.public_key.empty() && k.public_key != c.public_key)
    throw config::KeyFileError(key_file + ":" + std::to_string(k.public_line) +
                               ": public-key does not belong to the secret-key of this file (edited, or "
                               "lines of two key pairs)");
  c.secret_key = k.secret_key;
  for (const auto& a : config::read_allow_list(allow_file)) c.allowed.push_back({a.key, a.comment});
  c.key_file = key_file;
  c.allow_file = allow_file;
  return c;
}

std::string bind_problem(const std::string& endpoint, const CurveOptions& curve, bool insecure) {
  if (curve.enabled() && insecure)
    return "--insecure contradicts --key: with a key the stream is encrypted and only the allow-list may "
           "send; drop one of them";
  if (curve.enabled() || insecure || is_loopback(endpoint)) return "";
  return "--listen " + endpoint +
         " is not a loopback address: anyone who can reach it could send frames and fill the disk. Give "
         "--key SERVER.key and --allow CLIENTS (ZeroMQ CURVE: encrypted, and only the clients listed may "
         "send; make the keys with `povstream keygen --out PREFIX`), or --insecure to accept plaintext from "
         "anyone";
}

std::unique_ptr<CurveGuard> secure(zmq::context_t& ctx, zmq::socket_t& router, const CurveOptions& options) {
  if (!options.enabled()) return nullptr;
  return std::make_unique<Zap>(ctx, router, options);
}

}  // namespace povstream::server
