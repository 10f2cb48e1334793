#pragma once
// Whether the server answers, and keeping the link alive (docs/RELIABILITY.md): a Heartbeat message when
// nothing was sent for a while, ZeroMQ's own heartbeats (ZMTP PING/PONG) so that a stalled or vanished
// peer drops the connection, and a verdict "gone" when the connection is lost or no message came back for
// `timeout` after one that the peer answers. The socket monitor's events say what became of the connection:
// a connection made again after it was lost (a restarted or replacing server, or the same one on a new
// connection) is flagged, for the server knows a rank by the connection of its Hello, so the rank must say
// Hello again on the new one; and a failed handshake is kept for close's diagnosis.
//
// Everything but the accessors runs on the courier thread, which alone uses the socket; the atomics are
// read by the solver's thread.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <zmq.hpp>

namespace povstream::adaptor {

// Liveness: what the courier sends when quiet, and when it calls the peer gone.
struct Keepalive {
  std::chrono::milliseconds heartbeat{0};  // send `heartbeat_message` after this long quiet; 0: never
  std::chrono::milliseconds timeout{0};    // no answer this long after an answered message: gone
  std::string heartbeat_message;           // part 0 of the Heartbeat, serialized once
  // Called on the courier thread at each change of the verdict (alive = false: gone), with the reason.
  // Must be quick and must not throw.
  std::function<void(bool alive, const std::string& why)> on_change;
};

class Liveness {
 public:
  using Clock = std::chrono::steady_clock;

  // Sets ZeroMQ's heartbeats on `socket` (before it connects) and watches its connection events on an
  // in-process socket of `context`.
  Liveness(zmq::context_t& context, zmq::socket_t& socket, std::string endpoint, Keepalive keepalive);
  Liveness(const Liveness&) = delete;
  Liveness& operator=(const Liveness&) = delete;

  // Courier thread. Messages went into the socket at `now`; the quiet before a Heartbeat counts from here.
  void sent(Clock::time_point now) { last_sent_ = now; }
  // A message the peer answers went out at `now`: a silence after it counts against the peer.
  void expect_answer(Clock::time_point now) {
    if (!answer_due_) answer_due_ = now;
  }
  // Reads the socket monitor's connection events.
  void watch();
  // Once per wake-up: the Heartbeat when due, and the verdict (`got`: a message came from the peer). While
  // `closing`, the verdict is held: close reports what became of the run itself, and a server that exits
  // after the last Bye is not gone. Returns true while the peer fails (the connection is lost, or no
  // answer came for `timeout`), closing or not.
  bool keep_alive(Clock::time_point now, bool got, bool closing);
  // The socket was moved to `endpoint` at `now` (Route): a new connection, whose first handshake is not a
  // reconnection, and whose peer has nothing to answer yet. The verdict stands until that peer answers.
  void moved(std::string endpoint, Clock::time_point now);
  // At close, before the socket closes: stops the monitor.
  void stop_watching();

  // Any thread.
  // Whether a TCP connection to the endpoint was ever made, and whether a ZeroMQ handshake with a peer
  // of a matching socket type ever completed on it: what close says when the peer never answered.
  bool connected() const { return connected_.load(std::memory_order_acquire); }
  bool handshaken() const { return handshaken_.load(std::memory_order_acquire); }
  // The peer's verdict: true until it is found gone, true again when it answers.
  bool peer_alive() const { return alive_.load(std::memory_order_acquire); }
  // The connection was lost and not made again yet.
  bool link_down() const { return link_down_.load(std::memory_order_acquire); }
  // Times a ZeroMQ handshake completed again after the connection had been lost.
  std::uint64_t reconnections() const { return reconnections_.load(std::memory_order_acquire); }
  // True once after each such reconnection: the caller then says Hello again. Cheap when false.
  bool take_reconnected() {
    return reconnected_.load(std::memory_order_relaxed) && reconnected_.exchange(false);
  }
  // Heartbeat messages sent.
  std::uint64_t heartbeats() const { return heartbeats_.load(std::memory_order_relaxed); }
  // The most specific ZMQ_EVENT_HANDSHAKE_FAILED_* seen (0: none) and its value (ZAP status or protocol
  // error): a CURVE server that refused this client's key, or a security mismatch.
  int handshake_failure() const { return handshake_failure_.load(std::memory_order_acquire); }
  int handshake_failure_value() const { return handshake_failure_value_.load(std::memory_order_acquire); }

 private:
  zmq::socket_t& socket_;
  zmq::socket_t monitor_;  // the socket's connection events
  Keepalive keepalive_;
  std::string endpoint_;
  std::atomic<bool> connected_{false}, handshaken_{false};
  std::atomic<int> handshake_failure_{0}, handshake_failure_value_{0};
  int failure_rank_ = 0;                // how specific the kept failure is
  std::atomic<bool> link_down_{false};  // link_lost_ && !link_up_, for the closing thread
  bool link_up_ = false;                // a handshake completed and the connection was not lost since
  bool link_lost_ = false;  // the connection was lost (since open); the next handshake is a reconnection
  Clock::time_point last_sent_{};
  std::optional<Clock::time_point> answer_due_;  // the first answered message since the peer last spoke
  std::atomic<bool> alive_{true}, reconnected_{false};
  std::atomic<std::uint64_t> reconnections_{0}, heartbeats_{0};
};

}  // namespace povstream::adaptor
