#include "buffer_pool.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cstdlib>
#include <new>

namespace povstream::adaptor {
namespace {

// Idle buffers kept at most (a frame needs a header and a bulk part per patch, plus its end-of-frame).
constexpr std::size_t kPoolCount = 64;

// Large buffers are mapped and populated in one system call: faulting fresh pages in one by one on the
// solver's thread costs far more than the copy itself on a virtualized node. Small ones come from malloc.
constexpr std::size_t kMapThreshold = std::size_t(256) << 10;

// Capacities come in classes, so a released buffer fits the next message of about its size: headers
// differ by a few bytes from frame to frame (varints grow), and a buffer that never fits again would fill
// the pool until it evicted the large ones, which then cost a fresh mapping every frame. Small messages
// get a power of two from 256 bytes, large ones whole pages.
constexpr std::size_t kMinCapacity = 256;

std::size_t capacity_for(std::size_t size, std::size_t prefix) {
  if (size >= kMapThreshold) return ((prefix + size + 4095) / 4096) * 4096 - prefix;
  std::size_t c = kMinCapacity;
  while (c < size) c <<= 1;
  return c;
}

// An idle buffer serves a request if it is large enough and wastes at most half of itself.
bool fits(std::size_t capacity, std::size_t size) {
  return capacity >= size && capacity <= 2 * std::max(size, kMinCapacity);
}

// A buffer for `capacity` bytes behind `prefix` bytes of bookkeeping.
std::uint8_t* new_payload(std::size_t capacity, std::size_t prefix, std::size_t* map_bytes) {
  *map_bytes = 0;
  if (capacity >= kMapThreshold) {
    const std::size_t bytes = ((prefix + capacity + 4095) / 4096) * 4096;
    void* base = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (base != MAP_FAILED) {
      madvise(base, bytes, MADV_HUGEPAGE);
#ifdef MADV_POPULATE_WRITE
      madvise(base, bytes, MADV_POPULATE_WRITE);  // best effort: older kernels fault on first touch
#endif
      *map_bytes = bytes;
      return static_cast<std::uint8_t*>(base) + prefix;
    }
  }
  void* base = std::aligned_alloc(prefix, prefix + capacity);
  if (!base) throw std::bad_alloc();
  return static_cast<std::uint8_t*>(base) + prefix;
}

// `map_bytes` as new_payload gave it.
void free_payload(std::uint8_t* payload, std::size_t prefix, std::size_t map_bytes) {
  if (map_bytes)
    munmap(payload - prefix, map_bytes);
  else
    std::free(payload - prefix);
}

}  // namespace

void BufferPool::zmq_free(void* data, void* /*hint*/) {
  auto* payload = static_cast<std::uint8_t*>(data);
  prefix_of(payload)->state->release(payload);
}

Bulk& Bulk::operator=(Bulk&& o) noexcept {
  if (this != &o) {
    if (data_) BufferPool::prefix_of(data_)->state->release(data_);
    data_ = o.data_;
    size_ = o.size_;
    o.data_ = nullptr;
    o.size_ = 0;
  }
  return *this;
}

Bulk::~Bulk() {
  if (data_) BufferPool::prefix_of(data_)->state->release(data_);
}

std::uint8_t* Bulk::release() {
  std::uint8_t* d = data_;
  data_ = nullptr;
  size_ = 0;
  return d;
}

void BufferPool::State::release(std::uint8_t* payload) {
  Prefix* p = prefix_of(payload);
  if (p->in_flight) {
    p->in_flight = false;
    in_flight.fetch_sub(p->size);
    progress.notify();
  }
  {
    std::lock_guard<std::mutex> lock(pool_mutex);
    if (pool.size() < kPoolCount && pool_bytes + p->capacity <= pool_limit) {
      pool.push_back(payload);
      pool_bytes += p->capacity;
      return;
    }
  }
  free_payload(payload, kPrefix, p->map_bytes);
}

BufferPool::State::~State() {
  for (std::uint8_t* p : pool) free_payload(p, kPrefix, prefix_of(p)->map_bytes);
}

BufferPool::BufferPool(std::size_t max_in_flight) : max_(max_in_flight), state_(std::make_shared<State>()) {
  // Idle buffers kept for reuse: enough for a few frames, never more than the queue itself.
  state_->pool_limit = std::min<std::size_t>(max_in_flight, std::size_t(64) << 20);
}

Bulk BufferPool::allocate(std::size_t size) {
  {
    // Best fit among the idle buffers.
    std::lock_guard<std::mutex> lock(state_->pool_mutex);
    auto& pool = state_->pool;
    auto best = pool.end();
    for (auto it = pool.begin(); it != pool.end(); ++it) {
      const std::size_t cap = prefix_of(*it)->capacity;
      if (fits(cap, size) && (best == pool.end() || cap < prefix_of(*best)->capacity)) best = it;
    }
    if (best != pool.end()) {
      std::uint8_t* payload = *best;
      *best = pool.back();
      pool.pop_back();
      state_->pool_bytes -= prefix_of(payload)->capacity;
      prefix_of(payload)->size = size;
      return Bulk(payload, size);
    }
  }
  const std::size_t capacity = capacity_for(size, kPrefix);
  std::size_t map_bytes = 0;
  std::uint8_t* payload = new_payload(capacity, kPrefix, &map_bytes);
  *prefix_of(payload) = Prefix{size, capacity, state_.get(), false, map_bytes};
  return Bulk(payload, size);
}

std::size_t BufferPool::pooled() const {
  std::lock_guard<std::mutex> lock(state_->pool_mutex);
  return state_->pool.size();
}

bool BufferPool::reserve(std::size_t bytes, std::chrono::milliseconds wait) {
  if (state_->in_flight.load() + bytes <= max_) return true;
  if (wait.count() <= 0) return false;
  std::unique_lock<std::mutex> lock(state_->progress.mutex);
  return state_->progress.changed.wait_for(lock, wait,
                                           [&] { return state_->in_flight.load() + bytes <= max_; });
}

}  // namespace povstream::adaptor
