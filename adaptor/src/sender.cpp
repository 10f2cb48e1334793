#include "sender.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <optional>

namespace povstream::adaptor {
namespace {

// Each payload is preceded by its bookkeeping, so ZeroMQ's free callback needs no lookup.
struct Prefix {
  std::size_t size;      // bytes in use
  std::size_t capacity;  // bytes allocated
  Sender::State* state;
  bool in_flight;         // counted in State::in_flight (handed to ZeroMQ)
  std::size_t map_bytes;  // > 0: an mmap of that size (large buffers), else malloc'd
};
constexpr std::size_t kPrefix = 64;  // keeps the payload cache-line aligned
static_assert(sizeof(Prefix) <= kPrefix, "prefix too large");

constexpr const char* kMonitor = "inproc://povstream-sender-monitor";  // one per Sender's own context

// Idle buffers kept at most (a frame needs a header and a bulk part per patch, plus its end-of-frame).
constexpr std::size_t kPoolCount = 64;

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

Prefix* prefix_of(std::uint8_t* payload) {
  return reinterpret_cast<Prefix*>(payload - kPrefix);
}

// Large buffers are mapped and populated in one system call: faulting fresh pages in one by one on the
// solver's thread costs far more than the copy itself on a virtualized node. Small ones come from malloc.
constexpr std::size_t kMapThreshold = std::size_t(256) << 10;

// Capacities come in classes, so a released buffer fits the next message of about its size: headers
// differ by a few bytes from frame to frame (varints grow), and a buffer that never fits again would fill
// the pool until it evicted the large ones, which then cost a fresh mapping every frame. Small messages
// get a power of two from 256 bytes, large ones whole pages.
constexpr std::size_t kMinCapacity = 256;

std::size_t capacity_for(std::size_t size) {
  if (size >= kMapThreshold) return ((kPrefix + size + 4095) / 4096) * 4096 - kPrefix;
  std::size_t c = kMinCapacity;
  while (c < size) c <<= 1;
  return c;
}

// An idle buffer serves a request if it is large enough and wastes at most half of itself.
bool fits(std::size_t capacity, std::size_t size) {
  return capacity >= size && capacity <= 2 * std::max(size, kMinCapacity);
}

std::uint8_t* new_payload(std::size_t capacity, std::size_t* map_bytes) {
  *map_bytes = 0;
  if (capacity >= kMapThreshold) {
    const std::size_t bytes = ((kPrefix + capacity + 4095) / 4096) * 4096;
    void* base = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (base != MAP_FAILED) {
      madvise(base, bytes, MADV_HUGEPAGE);
#ifdef MADV_POPULATE_WRITE
      madvise(base, bytes, MADV_POPULATE_WRITE);  // best effort: older kernels fault on first touch
#endif
      *map_bytes = bytes;
      return static_cast<std::uint8_t*>(base) + kPrefix;
    }
  }
  void* base = std::aligned_alloc(kPrefix, kPrefix + capacity);
  if (!base) throw std::bad_alloc();
  return static_cast<std::uint8_t*>(base) + kPrefix;
}

void free_payload(std::uint8_t* payload) {
  if (const std::size_t m = prefix_of(payload)->map_bytes)
    munmap(payload - kPrefix, m);
  else
    std::free(payload - kPrefix);
}

void zmq_free(void* data, void* /*hint*/) {
  auto* payload = static_cast<std::uint8_t*>(data);
  prefix_of(payload)->state->release(payload);
}

}  // namespace

Bulk& Bulk::operator=(Bulk&& o) noexcept {
  if (this != &o) {
    if (data_) prefix_of(data_)->state->release(data_);
    data_ = o.data_;
    size_ = o.size_;
    o.data_ = nullptr;
    o.size_ = 0;
  }
  return *this;
}

Bulk::~Bulk() {
  if (data_) prefix_of(data_)->state->release(data_);
}

std::uint8_t* Bulk::release() {
  std::uint8_t* d = data_;
  data_ = nullptr;
  size_ = 0;
  return d;
}

void Sender::State::release(std::uint8_t* payload) {
  Prefix* p = prefix_of(payload);
  if (p->in_flight) {
    p->in_flight = false;
    in_flight.fetch_sub(p->size);
    std::lock_guard<std::mutex> lock(mutex);
    drained.notify_all();
  }
  {
    std::lock_guard<std::mutex> lock(pool_mutex);
    if (pool.size() < kPoolCount && pool_bytes + p->capacity <= pool_limit) {
      pool.push_back(payload);
      pool_bytes += p->capacity;
      return;
    }
  }
  free_payload(payload);
}

Sender::State::~State() {
  for (std::uint8_t* p : pool) free_payload(p);
}

Sender::Sender(const std::string& endpoint, std::size_t max_in_flight, Inbox inbox, SocketSetup setup,
               Keepalive keepalive)
    : max_(max_in_flight),
      state_(std::make_shared<State>()),
      context_(1),
      socket_(context_, zmq::socket_type::dealer),
      inbox_(std::move(inbox)),
      keepalive_(std::move(keepalive)),
      endpoint_(endpoint) {
  // Idle buffers kept for reuse: enough for a few frames, never more than the queue itself.
  state_->pool_limit = std::min<std::size_t>(max_in_flight, std::size_t(64) << 20);
  // The byte bound is ours; ZeroMQ's message bound only caps the count of tiny control messages.
  socket_.set(zmq::sockopt::sndhwm, 100000);
  socket_.set(zmq::sockopt::linger, 0);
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
    monitor_ = zmq::socket_t(context_, zmq::socket_type::pair);
    monitor_.set(zmq::sockopt::linger, 0);
    monitor_.connect(kMonitor);
  }
  if (setup) setup(socket_);  // security (CURVE keys) and other options that must precede connect
  socket_.connect(endpoint);
  queue_.reserve(256);
  last_sent_ = Clock::now();
  courier_ = std::thread([this] { courier(); });
}

void Sender::courier() {
  std::vector<Outgoing> batch;
  batch.reserve(256);
  // The period doubles while there is nothing to move (up to kCourierIdlePeriod) and drops back to
  // kCourierPeriod with the next message: sparse frames cost few wake-ups on cores the solver's ranks
  // share, and a frame waits at most one idle period.
  auto period = kCourierPeriod;
  for (;;) {
    const bool last = stop_.load(std::memory_order_acquire);  // read before the final swap
    lock();
    batch.swap(queue_);
    unlock();
    const bool moved = !batch.empty();
    deliver(batch, Clock::now());
    if (last) return;
    const bool got = receive();
    keep_alive(Clock::now(), got);
    period = moved || got || flushing_.load(std::memory_order_relaxed)
                 ? kCourierPeriod
                 : std::min(period * 2, kCourierIdlePeriod);
    std::this_thread::sleep_for(period);
  }
}

// Runs on the courier thread, once per wake-up: the Heartbeat when nothing was sent for a while (only on a
// live connection: while it is down ZeroMQ would queue them for nobody), and the verdict on the peer.
void Sender::keep_alive(Clock::time_point now, bool got) {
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
  // Close reports what became of the run itself; a server that exits after the last Bye is not gone.
  if (flushing_.load(std::memory_order_relaxed)) return;
  const bool alive = alive_.load(std::memory_order_relaxed);
  if (alive && !why.empty()) {
    alive_.store(false, std::memory_order_release);
    if (keepalive_.on_change) keepalive_.on_change(false, why);
  } else if (!alive && got && link_up_) {
    alive_.store(true, std::memory_order_release);
    if (keepalive_.on_change) keepalive_.on_change(true, endpoint_ + " answers again");
  }
}

// Runs on the courier thread: reads what the peer sent, without waiting. A bounded number per wake-up, so
// a peer that floods us cannot keep the courier from sending. Returns true if a message arrived. The
// connection events are read after the messages and before the inbox sees them: a message's connection
// was made before the message came, so the inbox never learns of a new server (an Ack asking for the run
// again) before the reconnection it came on is flagged.
bool Sender::receive() {
  constexpr int kMaxPerWakeUp = 256;
  std::vector<zmq::message_t> firsts;  // part 0 of each message
  std::uint64_t complete = 0;
  try {
    zmq::message_t part;
    for (int i = 0; i < kMaxPerWakeUp && socket_.recv(part, zmq::recv_flags::dontwait); ++i) {
      const bool first = !more_;
      more_ = part.more();
      if (first && inbox_) firsts.push_back(std::move(part));
      if (!more_) ++complete;
    }
  } catch (const zmq::error_t&) {
  }
  watch();
  for (const zmq::message_t& m : firsts) {
    try {
      inbox_(m.data<std::uint8_t>(), m.size());
    } catch (...) {
    }
  }
  if (complete == 0) return false;
  received_.fetch_add(complete, std::memory_order_release);
  std::lock_guard<std::mutex> lock(state_->mutex);
  state_->drained.notify_all();  // close may be waiting for this answer
  return true;
}

// Runs on the courier thread: nothing may escape it (an exception there would terminate the solver). A
// message ZeroMQ refuses or fails on is released and counted.
void Sender::deliver(std::vector<Outgoing>& batch, Clock::time_point now) {
  if (!batch.empty()) last_sent_ = now;
  for (const Outgoing& m : batch) {
    if (m.answered && !answer_due_) answer_due_ = now;
    // From here the message_t objects own the buffers and release them (crediting) when ZeroMQ is done.
    zmq::message_t head(m.header, m.header_size, zmq_free, nullptr);
    std::optional<zmq::message_t> body;
    if (m.bulk) body.emplace(m.bulk, m.bulk_size, zmq_free, nullptr);
    try {
      const auto more = body ? zmq::send_flags::sndmore : zmq::send_flags::none;
      bool sent = socket_.send(head, zmq::send_flags::dontwait | more).has_value();
      // ZeroMQ accepts the remaining parts of a multipart message once the first part went in.
      if (sent && body) sent = socket_.send(*body, zmq::send_flags::dontwait).has_value();
      if (!sent) refused_.fetch_add(1, std::memory_order_relaxed);
    } catch (const zmq::error_t&) {
      refused_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  batch.clear();
}

// Runs on the courier thread: reads the monitor's events (part 0: a 16-bit event and a 32-bit value).
void Sender::watch() {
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

Sender::~Sender() {
  if (!closed_) flush_and_close(std::chrono::milliseconds(0), std::chrono::milliseconds(0));
}

Bulk Sender::allocate(std::size_t size) {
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
  const std::size_t capacity = capacity_for(size);
  std::size_t map_bytes = 0;
  std::uint8_t* payload = new_payload(capacity, &map_bytes);
  *prefix_of(payload) = Prefix{size, capacity, state_.get(), false, map_bytes};
  return Bulk(payload, size);
}

std::size_t Sender::pooled() const {
  std::lock_guard<std::mutex> lock(state_->pool_mutex);
  return state_->pool.size();
}

bool Sender::reserve(std::size_t bytes, std::chrono::milliseconds wait) {
  if (state_->in_flight.load() + bytes <= max_) return true;
  if (wait.count() <= 0) return false;
  std::unique_lock<std::mutex> lock(state_->mutex);
  return state_->drained.wait_for(lock, wait, [&] { return state_->in_flight.load() + bytes <= max_; });
}

void Sender::send(Bulk header, Bulk bulk, bool answered) {
  auto adopt = [this](Bulk& b) {
    std::uint8_t* payload = b.release();
    if (payload) {
      prefix_of(payload)->in_flight = true;
      state_->in_flight.fetch_add(prefix_of(payload)->size);
    }
    return payload;
  };
  Outgoing m{};
  m.header = adopt(header);
  m.header_size = prefix_of(m.header)->size;
  if ((m.bulk = adopt(bulk))) m.bulk_size = prefix_of(m.bulk)->size;
  m.answered = answered;
  lock();
  queue_.push_back(m);
  unlock();
}

bool Sender::flush_and_close(std::chrono::milliseconds total, std::chrono::milliseconds stall,
                             const std::function<bool()>& done, const std::function<bool()>& again) {
  using clock = std::chrono::steady_clock;
  constexpr auto kTick = std::chrono::milliseconds(20);
  // The courier keeps moving the queue into the socket and reading the peer's answers while we wait.
  flushing_.store(true, std::memory_order_relaxed);
  const auto start = clock::now();
  auto last_wake = start;
  clock::duration quiet{0};  // waited without progress, counting only this process's own waiting
  std::size_t last = state_->in_flight.load();
  std::uint64_t last_received = received();
  auto finished = [&] { return state_->in_flight.load() == 0 && (!done || done()); };
  bool ok = false;
  if (courier_.joinable()) {
    std::unique_lock<std::mutex> lock(state_->mutex);
    while (!(ok = finished())) {
      bool progress = false;
      if (again) {
        lock.unlock();  // `again` sends, and ZeroMQ's I/O thread takes this mutex to credit what it sent
        progress = again();
        lock.lock();
        if ((ok = finished())) break;
      }
      const auto now = clock::now();
      const std::size_t cur = state_->in_flight.load();
      const std::uint64_t got = received();
      if (cur < last || got != last_received) progress = true;
      last = cur;
      last_received = got;
      const bool peer_may_return = received() > 0 && link_down_.load(std::memory_order_acquire);
      if (progress)
        quiet = clock::duration(0);
      else if (!peer_may_return)
        quiet += std::min<clock::duration>(now - last_wake, 5 * kTick);
      last_wake = now;
      if (now - start >= total || quiet >= stall) break;
      state_->drained.wait_for(lock, kTick);
    }
  }
  // The courier hands over what is still queued, then stops.
  stop_.store(true, std::memory_order_release);
  if (courier_.joinable()) courier_.join();
  const bool drained = state_->in_flight.load() == 0;
  // Drained: the last bytes sit in ZeroMQ's socket buffer, linger lets them reach a live peer.
  socket_.set(zmq::sockopt::linger, drained ? 1000 : 0);
  if (monitor_) {
    zmq_socket_monitor(socket_.handle(), nullptr, 0);
    monitor_.close();
  }
  socket_.close();
  context_.close();  // returns once ZeroMQ released every message (crediting in_flight)
  closed_ = true;
  return ok && drained;
}

}  // namespace povstream::adaptor
