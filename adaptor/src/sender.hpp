#pragma once
// The adaptor's side of the wire: a ZeroMQ DEALER socket that dials out to the server (which binds a
// ROUTER and answers on the same connection), plus the bounded queue. The queue is not a container of our
// own: every message is handed to ZeroMQ zero-copy, and the bytes count as "in flight" until ZeroMQ frees
// them after writing them to the network. That count is the bound the drop/block policy enforces, so
// memory stays within `queue_mb` whatever the server does. Freed buffers go back to a small pool: the next
// frame fills memory that is already mapped instead of faulting in fresh pages on the solver's thread.
//
// The solver's thread never enters the kernel to send. ZeroMQ's send wakes its I/O thread when that
// thread sleeps, which is every frame when frames are sparse, and a cross-CPU wake-up is expensive for the
// waker on a virtual machine (an inter-processor interrupt is a hypervisor exit; docs/BENCHMARKS.md). So
// send() only appends to a hand-over queue under a spinlock, and a courier thread that wakes on its own
// timer (kCourierPeriod, longer when idle) moves the queue into the socket; the wake-up of ZeroMQ's I/O
// thread is then the courier's cost, and a frame reaches the network one period later. The courier, which
// alone owns the socket, also reads what the server sends back (its acknowledgements), without blocking,
// once per wake-up, and hands each message to the inbox.
//
// The courier also keeps the link alive and says whether the peer answers (Keepalive): a Heartbeat
// message when nothing was sent for a while, ZeroMQ's own heartbeats (ZMTP PING/PONG) so that a stalled
// or vanished peer drops the connection, and a verdict "gone" when the connection is lost or no message
// came back for `timeout` after one that the peer answers. A connection made again after it was lost
// (a restarted or replacing server, or the same one on a new connection) is flagged: the server knows a
// rank by the connection of its Hello, so the rank must say Hello again on the new one.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

namespace povstream::adaptor {

class Sender;

// A heap buffer ZeroMQ can take over without copying. Get one from Sender::allocate.
class Bulk {
 public:
  Bulk() = default;
  Bulk(Bulk&& o) noexcept : data_(o.data_), size_(o.size_) {
    o.data_ = nullptr;
    o.size_ = 0;
  }
  Bulk& operator=(Bulk&& o) noexcept;
  ~Bulk();
  std::uint8_t* data() { return data_; }
  std::size_t size() const { return size_; }

 private:
  friend class Sender;
  Bulk(std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint8_t* release();
  std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
};

// How often the courier moves queued messages into the socket while messages come (the latency it adds
// to a frame), and at most how long it sleeps when none come (the latency of the first frame after a
// pause, and an idle adaptor's ~60 wake-ups a second).
inline constexpr std::chrono::microseconds kCourierPeriod{1000};
inline constexpr std::chrono::microseconds kCourierIdlePeriod{16000};

// Liveness: what the courier sends when quiet, and when it calls the peer gone.
struct Keepalive {
  std::chrono::milliseconds heartbeat{0};  // send `heartbeat_message` after this long quiet; 0: never
  std::chrono::milliseconds timeout{0};    // no answer this long after an answered message: gone
  std::string heartbeat_message;           // part 0 of the Heartbeat, serialized once
  // Called on the courier thread at each change of the verdict (alive = false: gone), with the reason.
  // Must be quick and must not throw.
  std::function<void(bool alive, const std::string& why)> on_change;
};
class Sender {
 public:
  // Called on the courier thread with part 0 of every message the peer sends (further parts are
  // skipped). Must be quick and must not throw.
  using Inbox = std::function<void(const std::uint8_t* data, std::size_t size)>;

  // Called with the socket before it connects (socket options such as CURVE keys). May throw.
  using SocketSetup = std::function<void(zmq::socket_t&)>;

  using Keepalive = adaptor::Keepalive;

  Sender(const std::string& endpoint, std::size_t max_in_flight, Inbox inbox = {}, SocketSetup setup = {},
         Keepalive keepalive = {});
  ~Sender();
  Sender(const Sender&) = delete;
  Sender& operator=(const Sender&) = delete;

  Bulk allocate(std::size_t size);
  // True if `bytes` more fit under the bound, waiting at most `wait` for ZeroMQ to drain.
  bool reserve(std::size_t bytes, std::chrono::milliseconds wait);
  // Queues header (+ bulk) as one multipart message for the courier; never blocks, makes no system call.
  // The bytes count as in flight from here on. `answered`: the peer answers this message (a Hello, an
  // end of frame, a Bye), so a silence after it counts against the peer's liveness.
  void send(Bulk header, Bulk bulk = Bulk(), bool answered = false);
  std::size_t in_flight() const { return state_->in_flight.load(); }
  // Messages ZeroMQ refused (its message high-water mark, only reachable with no server for a very long
  // time, or no connection left after the peer broke it off); the courier released them.
  std::uint64_t refused() const { return refused_.load(std::memory_order_relaxed); }
  // Messages received from the peer (handed to the inbox).
  std::uint64_t received() const { return received_.load(std::memory_order_acquire); }
  // Whether a TCP connection to the endpoint was ever made, and whether a ZeroMQ handshake with a peer
  // of a matching socket type ever completed on it: what close says when the peer never answered.
  bool connected() const { return connected_.load(std::memory_order_acquire); }
  bool handshaken() const { return handshaken_.load(std::memory_order_acquire); }
  // The peer's verdict (Keepalive): true until it is found gone, true again when it answers.
  bool peer_alive() const { return alive_.load(std::memory_order_acquire); }
  // Times a ZeroMQ handshake completed again after the connection had been lost.
  std::uint64_t reconnections() const { return reconnections_.load(std::memory_order_acquire); }
  // True once after each such reconnection: the caller then says Hello again. Cheap when false.
  bool take_reconnected() {
    return reconnected_.load(std::memory_order_relaxed) && reconnected_.exchange(false);
  }
  // Heartbeat messages the courier sent.
  std::uint64_t heartbeats() const { return heartbeats_.load(std::memory_order_relaxed); }
  // The most specific ZMQ_EVENT_HANDSHAKE_FAILED_* seen (0: none) and its value (ZAP status or protocol
  // error): a CURVE server that refused this client's key, or a security mismatch.
  int handshake_failure() const { return handshake_failure_.load(std::memory_order_acquire); }
  int handshake_failure_value() const { return handshake_failure_value_.load(std::memory_order_acquire); }
  // Idle buffers kept for reuse.
  std::size_t pooled() const;
  std::size_t max_in_flight() const { return max_; }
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

  // Shared with ZeroMQ's I/O thread, which releases the buffers it has sent.
  struct State {
    std::atomic<std::size_t> in_flight{0};
    std::mutex mutex;
    std::condition_variable drained;
    std::mutex pool_mutex;
    std::vector<std::uint8_t*> pool;  // idle payloads
    std::size_t pool_bytes = 0, pool_limit = 0;
    ~State();
    void release(std::uint8_t* payload);
  };

 private:
  struct Outgoing {
    std::uint8_t* header;  // pooled payloads, already counted in flight
    std::size_t header_size;
    std::uint8_t* bulk;  // nullptr: a header-only message
    std::size_t bulk_size;
    bool answered;
  };
  using Clock = std::chrono::steady_clock;
  void courier();
  void deliver(std::vector<Outgoing>& batch, Clock::time_point now);
  bool receive();
  void watch();
  void keep_alive(Clock::time_point now, bool got);
  void lock() {
    while (queue_lock_.test_and_set(std::memory_order_acquire)) {
    }
  }
  void unlock() { queue_lock_.clear(std::memory_order_release); }

  std::size_t max_;
  std::shared_ptr<State> state_;
  zmq::context_t context_;
  zmq::socket_t socket_;   // used by the courier only (ZeroMQ sockets are single-threaded)
  zmq::socket_t monitor_;  // the socket's connection events (courier only)
  Inbox inbox_;
  bool more_ = false;  // the courier is inside a multipart message it receives
  // The hand-over queue: held for a push_back or a swap, never across a system call.
  std::atomic_flag queue_lock_ = ATOMIC_FLAG_INIT;
  std::vector<Outgoing> queue_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> flushing_{false};  // close waits: the courier polls at its short period
  std::atomic<std::uint64_t> received_{0};
  std::atomic<bool> connected_{false}, handshaken_{false};
  std::atomic<int> handshake_failure_{0}, handshake_failure_value_{0};
  int failure_rank_ = 0;  // how specific the kept failure is (courier only)
  std::atomic<std::uint64_t> refused_{0};
  // Liveness, written by the courier only (the atomics are read by the solver's thread).
  Keepalive keepalive_;
  std::string endpoint_;
  std::atomic<bool> link_down_{false};  // link_lost_ && !link_up_, for the closing thread
  bool link_up_ = false;                // a handshake completed and the connection was not lost since
  bool link_lost_ = false;  // the connection was lost (since open); the next handshake is a reconnection
  Clock::time_point last_sent_{};
  std::optional<Clock::time_point> answer_due_;  // the first answered message since the peer last spoke
  std::atomic<bool> alive_{true}, reconnected_{false};
  std::atomic<std::uint64_t> reconnections_{0}, heartbeats_{0};
  std::thread courier_;
  bool closed_ = false;
};

}  // namespace povstream::adaptor
