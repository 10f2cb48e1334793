#pragma once
// The adaptor's side of the wire: a ZeroMQ DEALER socket that dials out to the server (which binds a
// ROUTER and answers on the same connection). A composition of one part per concern:
// - BufferPool (buffer_pool.hpp): the pooled zero-copy buffers and the bound on the bytes in flight;
// - Courier (courier.hpp): the thread that alone uses the socket, its timer and the hand-over queue;
// - Acks (acks.hpp): what the server sends back, handed to the inbox;
// - Liveness (liveness.hpp): heartbeats, the verdict on the server, the socket monitor's events;
// - Route (route.hpp): which server process the rank speaks to, and the move at a Hello.
// The solver's thread touches only the pool and the hand-over queue: no system call, no wait on the
// network.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <zmq.hpp>

#include "acks.hpp"
#include "buffer_pool.hpp"
#include "courier.hpp"
#include "liveness.hpp"
#include "route.hpp"

namespace povstream::adaptor {

class Sender {
 public:
  using Inbox = Acks::Inbox;
  // Called with the socket before it connects (socket options such as CURVE keys). May throw.
  using SocketSetup = std::function<void(zmq::socket_t&)>;
  using Keepalive = adaptor::Keepalive;
  using Move = Route::Move;
  using Warn = Courier::Warn;

  // `endpoint` is the front: where the rank speaks until a server redirects it, and returns to.
  Sender(const std::string& endpoint, std::size_t max_in_flight, Inbox inbox = {}, SocketSetup setup = {},
         Keepalive keepalive = {}, Warn warn = {});
  ~Sender();
  Sender(const Sender&) = delete;
  Sender& operator=(const Sender&) = delete;

  Bulk allocate(std::size_t size) { return pool_.allocate(size); }
  // True if `bytes` more fit under the bound, waiting at most `wait` for ZeroMQ to drain.
  bool reserve(std::size_t bytes, std::chrono::milliseconds wait) { return pool_.reserve(bytes, wait); }
  // Queues header (+ bulk) as one multipart message for the courier; never blocks, makes no system call.
  // The bytes count as in flight from here on. `answered`: the peer answers this message (a Hello, an
  // end of frame, a Bye), so a silence after it counts against the peer's liveness.
  void send(Bulk header, Bulk bulk = Bulk(), bool answered = false);
  // Queues a Hello (answered): the message a connection's stream starts with, so a move asked for
  // (redirect, back_to_front) is made right before it goes into the socket.
  void send_hello(Bulk header);
  // Courier thread (the inbox): a server sent the rank to `endpoint` (normalized). True if the rank is to
  // move there, at its next Hello (take_move then says so once).
  bool redirect(const std::string& endpoint) { return route_.redirect(endpoint); }
  // Once per move asked: the rank must say Hello again (Redirect: to follow a server's redirect; Front:
  // back to the front after the redirected server was lost). Cheap when None.
  Move take_move() { return route_.take_asked(); }
  // Where the next Hello goes.
  std::string destination() const { return route_.destination(); }
  std::size_t in_flight() const { return pool_.in_flight(); }
  std::size_t max_in_flight() const { return pool_.max_in_flight(); }
  // Idle buffers kept for reuse.
  std::size_t pooled() const { return pool_.pooled(); }
  std::uint64_t refused() const { return courier_.refused(); }
  // Moves made at a server's redirect, by the courier at the first answer or at a Hello said again.
  std::uint64_t redirects() const { return courier_.redirects(); }
  std::uint64_t received() const { return acks_.received(); }
  bool connected() const { return liveness_.connected(); }
  bool handshaken() const { return liveness_.handshaken(); }
  bool peer_alive() const { return liveness_.peer_alive(); }
  std::uint64_t reconnections() const { return liveness_.reconnections(); }
  bool take_reconnected() { return liveness_.take_reconnected(); }
  std::uint64_t heartbeats() const { return liveness_.heartbeats(); }
  int handshake_failure() const { return liveness_.handshake_failure(); }
  int handshake_failure_value() const { return liveness_.handshake_failure_value(); }

  // Waits until everything is on the network and `done` holds (when given: e.g. the peer answered the last
  // message), for at most `total`, and gives up earlier when for `stall` nothing has drained and nothing
  // has arrived (no server, or one that stopped reading). The courier keeps sending and receiving
  // meanwhile. `again`, when given, is called on the caller's thread at every wake-up of the wait; it may
  // send more messages (a Hello said again to a peer that replaced the old one) and returns true if it did.
  // Then closes the socket. Returns true if everything drained and `done` held.
  //
  // The stall clock is held while the connection is down after the peer had answered: a peer that dropped
  // the connection is being restarted or replaced more often than gone for good, so it is waited for up
  // to `total`; a peer that never answered is given up after `stall`. The clock counts this process's own
  // waiting (each wake-up adds at most a few ticks), so a process stopped and continued (SIGSTOP) does not
  // find its stall used up by the time it was stopped.
  bool flush_and_close(std::chrono::milliseconds total, std::chrono::milliseconds stall,
                       const std::function<bool()>& done = {}, const std::function<bool()>& again = {});

 private:
  void queue(Bulk& header, Bulk& bulk, bool answered, bool opens);

  // In this order: the pool outlives the context, whose close returns once ZeroMQ released every buffer.
  BufferPool pool_;
  zmq::context_t context_;
  zmq::socket_t socket_;
  Acks acks_;
  Liveness liveness_;
  Route route_;
  Courier courier_;
  bool closed_ = false;
};

}  // namespace povstream::adaptor
