#include "liveness.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace povstream::adaptor {
namespace {

constexpr const char* kMonitor = "inproc://povstream-sender-monitor";  // one per Sender's own context

// How much a failed handshake says about its cause: a refused key or a security mismatch says the most,
// the peer hanging up without a word the least (0: not a failure).
int failure_rank(std::uint16_t event, std::uint32_t value) {
  if (event & ZMQ_EVENT_HANDSHAKE_FAILED_AUTH) return 4;
  if (event & ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL)
    return value == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH ||
                   value == ZMQ_PROTOCOL_ERROR_ZMTP_CRYPTOGRAPHIC
               ? 3
               : 2;
  if (event & ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL) return 1;
  return 0;
}

}  // namespace

Liveness::Liveness(zmq::context_t& context, zmq::socket_t& socket, std::string endpoint, Keepalive keepalive)
    : socket_(socket), keepalive_(std::move(keepalive)), endpoint_(std::move(endpoint)) {
  // ZeroMQ's heartbeats: a peer that stops answering PINGs (stopped, or its host gone without closing the
  // connection) has the connection dropped after `timeout`, which the monitor reports; the TTL lets the
  // server drop a rank that went silent the same way.
  if (keepalive_.heartbeat.count() > 0) {
    const auto ms = [](std::chrono::milliseconds d) {
      return static_cast<int>(std::clamp<long long>(d.count(), 1, 6553500));
    };
    const auto timeout = keepalive_.timeout.count() > 0 ? keepalive_.timeout : 5 * keepalive_.heartbeat;
    socket_.set(zmq::sockopt::heartbeat_ivl, ms(keepalive_.heartbeat));
    socket_.set(zmq::sockopt::heartbeat_timeout, ms(timeout));
    socket_.set(zmq::sockopt::heartbeat_ttl, std::max(100, ms(timeout)));
  }
  // What became of the connection, for close's diagnosis when the peer never answers and for the
  // liveness verdict: its events arrive on an in-process socket the courier reads beside the real one.
  if (zmq_socket_monitor(socket_.handle(), kMonitor,
                         ZMQ_EVENT_CONNECTED | ZMQ_EVENT_HANDSHAKE_SUCCEEDED | ZMQ_EVENT_DISCONNECTED |
                             ZMQ_EVENT_HANDSHAKE_FAILED_AUTH | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                             ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL) == 0) {
    monitor_ = zmq::socket_t(context, zmq::socket_type::pair);
    monitor_.set(zmq::sockopt::linger, 0);
    monitor_.connect(kMonitor);
  }
}

// The Heartbeat when nothing was sent for a while (only on a live connection: while it is down ZeroMQ
// would queue them for nobody), and the verdict on the peer.
bool Liveness::keep_alive(Clock::time_point now, bool got, bool closing) {
  if (got) answer_due_.reset();
  if (keepalive_.heartbeat.count() > 0 && link_up_ && now - last_sent_ >= keepalive_.heartbeat) {
    last_sent_ = now;
    try {
      zmq::message_t m(keepalive_.heartbeat_message.data(), keepalive_.heartbeat_message.size());
      if (socket_.send(m, zmq::send_flags::dontwait)) heartbeats_.fetch_add(1, std::memory_order_relaxed);
    } catch (const zmq::error_t&) {
    }
  }
  std::string why;
  if (link_lost_ && !link_up_) {
    why = "the connection to " + endpoint_ + " was lost";
  } else if (answer_due_ && keepalive_.timeout.count() > 0 && now - *answer_due_ >= keepalive_.timeout) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3g s", std::chrono::duration<double>(now - *answer_due_).count());
    why = "no answer from " + endpoint_ + " for " + buf;
  }
  if (closing) return !why.empty();
  const bool alive = alive_.load(std::memory_order_relaxed);
  if (alive && !why.empty()) {
    alive_.store(false, std::memory_order_release);
    if (keepalive_.on_change) keepalive_.on_change(false, why);
  } else if (!alive && got && link_up_) {
    alive_.store(true, std::memory_order_release);
    if (keepalive_.on_change) keepalive_.on_change(true, endpoint_ + " answers again");
  }
  return !why.empty();
}

void Liveness::moved(std::string endpoint, Clock::time_point now) {
  endpoint_ = std::move(endpoint);
  link_up_ = link_lost_ = false;
  link_down_.store(false, std::memory_order_release);
  reconnected_.store(false, std::memory_order_release);  // the Hello that opens the connection is said
  answer_due_.reset();
  last_sent_ = now;
}

// Reads the monitor's events (part 0: a 16-bit event and a 32-bit value).
void Liveness::watch() {
  if (!monitor_) return;
  try {
    zmq::message_t part;
    while (monitor_.recv(part, zmq::recv_flags::dontwait)) {
      if (!part.more()) continue;  // the event's endpoint
      std::uint16_t event = 0;
      std::uint32_t value = 0;
      if (part.size() >= sizeof event) std::memcpy(&event, part.data(), sizeof event);
      if (part.size() >= sizeof event + sizeof value)
        std::memcpy(&value, part.data<std::uint8_t>() + sizeof event, sizeof value);
      // ZeroMQ retries every 100 ms, and each attempt may fail differently: a peer that hangs up during
      // the handshake is sometimes seen to have sent its reason first and sometimes not (a reset discards
      // what was not read yet). The most specific failure seen is kept, so the diagnosis does not depend
      // on which attempt came last.
      if (const int rank = failure_rank(event, value); rank > 0 && rank >= failure_rank_) {
        failure_rank_ = rank;
        handshake_failure_value_.store(static_cast<int>(value), std::memory_order_relaxed);
        handshake_failure_.store(event, std::memory_order_release);
      }
      if (event & ZMQ_EVENT_CONNECTED) connected_.store(true, std::memory_order_release);
      if (event & ZMQ_EVENT_DISCONNECTED) {
        link_lost_ = link_lost_ || link_up_;
        link_up_ = false;
        link_down_.store(link_lost_, std::memory_order_release);
      }
      if (event & ZMQ_EVENT_HANDSHAKE_SUCCEEDED) {
        handshaken_.store(true, std::memory_order_release);
        // The handshake, not the TCP connection: a stopped server's kernel still accepts connections.
        if (link_lost_ && !link_up_) {
          reconnections_.fetch_add(1, std::memory_order_release);
          reconnected_.store(true, std::memory_order_release);
        }
        link_up_ = true;
        link_down_.store(false, std::memory_order_release);
      }
    }
  } catch (const zmq::error_t&) {
  }
}

void Liveness::stop_watching() {
  if (!monitor_) return;
  zmq_socket_monitor(socket_.handle(), nullptr, 0);
  monitor_.close();
}

}  // namespace povstream::adaptor
