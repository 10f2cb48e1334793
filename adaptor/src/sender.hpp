#pragma once
// The adaptor's side of the wire: a ZeroMQ PUSH socket that dials out to the server, plus the bounded
// queue. The queue is not a container of our own: every message is handed to ZeroMQ zero-copy, and the
// bytes count as "in flight" until ZeroMQ frees them after writing them to the network. That count is
// the bound the drop/block policy enforces, so memory stays within `queue_mb` whatever the server does.
// Freed buffers go back to a small pool: the next frame fills memory that is already mapped, instead of
// faulting in fresh pages (2-5x slower to fill on the solver's thread).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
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

class Sender {
 public:
  Sender(const std::string& endpoint, std::size_t max_in_flight);
  ~Sender();
  Sender(const Sender&) = delete;
  Sender& operator=(const Sender&) = delete;

  Bulk allocate(std::size_t size);
  // True if `bytes` more fit under the bound, waiting at most `wait` for ZeroMQ to drain.
  bool reserve(std::size_t bytes, std::chrono::milliseconds wait);
  // Sends header (+ bulk) as one multipart message without blocking. False if ZeroMQ refused it
  // (its message high-water mark); the buffers are released either way.
  bool send(Bulk header, Bulk bulk = Bulk());
  std::size_t in_flight() const { return state_->in_flight.load(); }
  std::size_t max_in_flight() const { return max_; }
  // Waits until everything is on the network, for at most `total`, and gives up earlier when nothing
  // has drained for `stall` (no server). Then closes the socket. Returns true if everything drained.
  bool flush_and_close(std::chrono::milliseconds total, std::chrono::milliseconds stall);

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
  std::size_t max_;
  std::shared_ptr<State> state_;
  zmq::context_t context_;
  zmq::socket_t socket_;
  bool closed_ = false;
};

}  // namespace povstream::adaptor
