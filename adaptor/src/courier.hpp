#pragma once
// The thread that moves the solver's messages into the socket. The solver's thread never enters the
// kernel to send: ZeroMQ's send wakes its I/O thread when that thread sleeps, which is every frame when
// frames are sparse, and a cross-CPU wake-up is expensive for the waker on a virtual machine (an
// inter-processor interrupt is a hypervisor exit; docs/BENCHMARKS.md). So the solver's thread only appends
// to a hand-over queue under a spinlock, and the courier, which wakes on its own timer (kCourierPeriod,
// longer when idle), moves the queue into the socket; the wake-up of ZeroMQ's I/O thread is then the
// courier's cost, and a frame reaches the network one period later. The courier alone uses the socket:
// once per wake-up it also reads what the server sends back (Acks), keeps the link alive (Liveness) and
// moves the connection where the rank is sent (Route).
//
// At the front, what follows a Hello is held in the courier until the server answered that Hello (at
// most kAnswerHold): the front of a K-process server job answers the Hello of a rank of another share
// with a redirect, and the frames the rank queued meanwhile would reach the front, which drops them. So
// the courier makes that move itself, says a copy of the Hello to the server the rank was sent to, and
// then hands it the held messages: a rank sent elsewhere loses no frame, from its first on. The solver's
// thread does not wait for any of this; the held messages count as in flight (the pool's bound).
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "acks.hpp"
#include "buffer_pool.hpp"
#include "liveness.hpp"
#include "route.hpp"

namespace povstream::adaptor {

// How often the courier moves queued messages into the socket while messages come (the latency it adds
// to a frame), and at most how long it sleeps when none come (the latency of the first frame after a
// pause, and an idle adaptor's ~60 wake-ups a second).
inline constexpr std::chrono::microseconds kCourierPeriod{1000};
inline constexpr std::chrono::microseconds kCourierIdlePeriod{16000};
// At most how long what follows a Hello at the front waits for its answer (less when server_timeout is
// shorter: a server counted gone is sent what was held at once). A server that answers later (or never)
// then gets the messages as if nothing was held; a redirect in a later answer is made at the
// solver's next Hello, and the frames in between are the front's to drop.
inline constexpr std::chrono::milliseconds kAnswerHold{2000};

class Courier {
 public:
  // One message handed over: pooled payloads, already counted in flight (BufferPool::hand_over).
  struct Outgoing {
    std::uint8_t* header;
    std::size_t header_size;
    std::uint8_t* bulk;  // nullptr: a header-only message
    std::size_t bulk_size;
    bool answered;  // the peer answers it (Liveness::expect_answer)
    bool opens;     // a Hello: a move the Route asks for is made right before it
  };
  // Called on the courier thread when a move cannot be made (ZeroMQ refuses the endpoint); the rank
  // stays where it is. Must be quick and must not throw.
  using Warn = std::function<void(const std::string& why)>;

  Courier(zmq::socket_t& socket, BufferPool& pool, Acks& acks, Liveness& liveness, Route& route,
          Warn warn = {});
  ~Courier();  // stops the thread if it still runs
  Courier(const Courier&) = delete;
  Courier& operator=(const Courier&) = delete;

  // Starts the thread, once the socket is connected.
  void start();
  // Any thread: queues `m` for the next wake-up. Never blocks, makes no system call; the lock is held for
  // a push_back only, never across a system call.
  void hand_over(const Outgoing& m) {
    lock();
    queue_.push_back(m);
    unlock();
  }
  // Close waits: the courier polls at its short period, and Liveness holds its verdict.
  void flushing() { flushing_.store(true, std::memory_order_relaxed); }
  // Hands over what is still queued, then stops; returns once the thread ended.
  void stop();
  bool running() const { return thread_.joinable(); }
  // Messages ZeroMQ refused (its message high-water mark, only reachable with no server for a very long
  // time, or no connection left after the peer broke it off); the courier released them.
  std::uint64_t refused() const { return refused_.load(std::memory_order_relaxed); }
  // Moves made at a server's redirect (not the returns to the front).
  std::uint64_t redirects() const { return redirects_.load(std::memory_order_relaxed); }

 private:
  using Clock = Liveness::Clock;
  void run();
  // What follows a Hello at the front until it is answered: a copy of the Hello, and the messages.
  struct Held {
    std::string hello;
    std::vector<Outgoing> messages;
    Clock::time_point until;
  };
  void deliver(std::vector<Outgoing>& batch, Clock::time_point now);
  void send(const Outgoing& m, Clock::time_point now);
  void send(zmq::message_t& head, zmq::message_t* body, bool answered, Clock::time_point now);
  void release(Clock::time_point now);
  bool receive();
  void move(Clock::time_point now);
  void lock() {
    while (queue_lock_.test_and_set(std::memory_order_acquire)) {
    }
  }
  void unlock() { queue_lock_.clear(std::memory_order_release); }

  zmq::socket_t& socket_;  // used by the courier thread only (ZeroMQ sockets are single-threaded)
  BufferPool& pool_;
  Acks& acks_;
  Liveness& liveness_;
  Route& route_;
  Warn warn_;
  // The hand-over queue: held for a push_back or a swap, never across a system call.
  std::atomic_flag queue_lock_ = ATOMIC_FLAG_INIT;
  std::vector<Outgoing> queue_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> flushing_{false};
  std::atomic<std::uint64_t> refused_{0};
  std::atomic<std::uint64_t> redirects_{0};
  std::optional<Held> held_;  // courier thread
  std::thread thread_;
};

}  // namespace povstream::adaptor
