#pragma once
// The buffers a rank sends, and the bound on them. The queue is not a container of our own: every message
// is handed to ZeroMQ zero-copy, and its bytes count as "in flight" from the hand-over until ZeroMQ frees
// them after writing them to the network. That count is the bound the drop/block policy enforces, so
// memory stays within `queue_mb` whatever the server does. Freed buffers go back to a small pool: the next
// frame fills memory that is already mapped instead of faulting in fresh pages on the solver's thread.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

namespace povstream::adaptor {

class BufferPool;

// A heap buffer ZeroMQ can take over without copying. Get one from BufferPool::allocate (Sender::allocate).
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
  friend class BufferPool;
  Bulk(std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint8_t* release();
  std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
};

class BufferPool {
 public:
  // Wakes whoever waits for the queue to move (reserve's and close's waits): ZeroMQ freed a buffer it had
  // sent, or the peer answered.
  struct Progress {
    std::mutex mutex;
    std::condition_variable changed;
    void notify() {
      std::lock_guard<std::mutex> lock(mutex);
      changed.notify_all();
    }
  };

  explicit BufferPool(std::size_t max_in_flight);
  BufferPool(const BufferPool&) = delete;
  BufferPool& operator=(const BufferPool&) = delete;

  Bulk allocate(std::size_t size);
  // True if `bytes` more fit under the bound, waiting at most `wait` for ZeroMQ to drain.
  bool reserve(std::size_t bytes, std::chrono::milliseconds wait);
  // Takes the buffer out of `b` (nullptr if it had none) and counts its `size` bytes in flight from here
  // on: the caller hands it to ZeroMQ with `zmq_free` as its free function. No lock, no system call.
  std::uint8_t* hand_over(Bulk& b, std::size_t& size) {
    std::uint8_t* payload = b.release();
    if (payload) {
      Prefix* p = prefix_of(payload);
      p->in_flight = true;
      size = p->size;
      state_->in_flight.fetch_add(p->size);
    }
    return payload;
  }
  // ZeroMQ's free function for a handed-over buffer (zmq_free_fn), called on its I/O thread: credits the
  // bytes and puts the buffer back into the pool.
  static void zmq_free(void* data, void* hint);

  std::size_t in_flight() const { return state_->in_flight.load(); }
  std::size_t max_in_flight() const { return max_; }
  // Idle buffers kept for reuse.
  std::size_t pooled() const;
  Progress& progress() { return state_->progress; }

 private:
  friend class Bulk;
  struct State;
  // Each payload is preceded by its bookkeeping, so ZeroMQ's free callback needs no lookup.
  struct Prefix {
    std::size_t size;      // bytes in use
    std::size_t capacity;  // bytes allocated
    State* state;
    bool in_flight;         // counted in State::in_flight (handed to ZeroMQ)
    std::size_t map_bytes;  // > 0: an mmap of that size (large buffers), else malloc'd
  };
  static constexpr std::size_t kPrefix = 64;  // keeps the payload cache-line aligned
  static_assert(sizeof(Prefix) <= kPrefix, "prefix too large");
  static Prefix* prefix_of(std::uint8_t* payload) { return reinterpret_cast<Prefix*>(payload - kPrefix); }

  // Shared with ZeroMQ's I/O thread, which releases the buffers it has sent.
  struct State {
    std::atomic<std::size_t> in_flight{0};
    Progress progress;
    std::mutex pool_mutex;
    std::vector<std::uint8_t*> pool;  // idle payloads
    std::size_t pool_bytes = 0, pool_limit = 0;
    ~State();
    void release(std::uint8_t* payload);
  };

  std::size_t max_;
  std::shared_ptr<State> state_;
};

}  // namespace povstream::adaptor
