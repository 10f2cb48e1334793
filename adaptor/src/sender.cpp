#include "sender.hpp"

#include <cstdlib>
#include <new>

namespace povstream::adaptor {
namespace {

// Each payload is preceded by its size (and the State to credit) so ZeroMQ's free callback can do
// the accounting without a per-message allocation.
struct Prefix {
  std::size_t size;
  Sender::State* state;
};
constexpr std::size_t kPrefix = 32;  // keeps the payload 32-byte aligned
static_assert(sizeof(Prefix) <= kPrefix, "prefix too large");

Prefix* prefix_of(std::uint8_t* payload) {
  return reinterpret_cast<Prefix*>(payload - kPrefix);
}

void zmq_free(void* data, void* /*hint*/) {
  auto* payload = static_cast<std::uint8_t*>(data);
  Prefix* p = prefix_of(payload);
  if (Sender::State* s = p->state) {
    s->in_flight.fetch_sub(p->size);
    std::lock_guard<std::mutex> lock(s->mutex);
    s->drained.notify_all();
  }
  Bulk::free_payload(payload);
}

}  // namespace

Bulk::Bulk(std::size_t size) : size_(size) {
  void* base = std::aligned_alloc(kPrefix, kPrefix + ((size + kPrefix - 1) / kPrefix) * kPrefix);
  if (!base) throw std::bad_alloc();
  data_ = static_cast<std::uint8_t*>(base) + kPrefix;
  *prefix_of(data_) = Prefix{size, nullptr};
}

Bulk& Bulk::operator=(Bulk&& o) noexcept {
  if (this != &o) {
    if (data_) free_payload(data_);
    data_ = o.data_;
    size_ = o.size_;
    o.data_ = nullptr;
    o.size_ = 0;
  }
  return *this;
}

Bulk::~Bulk() {
  if (data_) free_payload(data_);
}

std::uint8_t* Bulk::release() {
  std::uint8_t* d = data_;
  data_ = nullptr;
  size_ = 0;
  return d;
}

void Bulk::free_payload(std::uint8_t* payload) {
  std::free(payload - kPrefix);
}

Sender::Sender(const std::string& endpoint, std::size_t max_in_flight)
    : max_(max_in_flight),
      state_(std::make_shared<State>()),
      context_(1),
      socket_(context_, zmq::socket_type::push) {
  // The byte bound is ours; ZeroMQ's message bound only caps the count of tiny control messages.
  socket_.set(zmq::sockopt::sndhwm, 100000);
  socket_.set(zmq::sockopt::linger, 0);
  socket_.connect(endpoint);
}

Sender::~Sender() {
  if (!closed_) flush_and_close(std::chrono::milliseconds(0), std::chrono::milliseconds(0));
}

bool Sender::reserve(std::size_t bytes, std::chrono::milliseconds wait) {
  if (state_->in_flight.load() + bytes <= max_) return true;
  if (wait.count() <= 0) return false;
  std::unique_lock<std::mutex> lock(state_->mutex);
  return state_->drained.wait_for(lock, wait, [&] { return state_->in_flight.load() + bytes <= max_; });
}

static zmq::message_t adopt(Bulk& b, Sender::State* state) {
  const std::size_t n = b.size();
  std::uint8_t* payload = b.release();
  prefix_of(payload)->state = state;
  state->in_flight.fetch_add(n);
  return zmq::message_t(payload, n, zmq_free, nullptr);
}

bool Sender::send(Bulk header, Bulk bulk) {
  const bool has_bulk = bulk.data() != nullptr;
  zmq::message_t head = adopt(header, state_.get());
  auto flags = zmq::send_flags::dontwait | (has_bulk ? zmq::send_flags::sndmore : zmq::send_flags::none);
  if (!socket_.send(head, flags)) return false;  // message_t frees and credits on destruction
  if (has_bulk) {
    // ZeroMQ accepts the remaining parts of a multipart message once the first part went in.
    zmq::message_t body = adopt(bulk, state_.get());
    if (!socket_.send(body, zmq::send_flags::dontwait)) return false;
  }
  return true;
}

bool Sender::flush_and_close(std::chrono::milliseconds total, std::chrono::milliseconds stall) {
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  auto last_progress = start;
  std::size_t last = state_->in_flight.load();
  {
    std::unique_lock<std::mutex> lock(state_->mutex);
    while (state_->in_flight.load() > 0) {
      const auto now = clock::now();
      const std::size_t cur = state_->in_flight.load();
      if (cur < last) {
        last = cur;
        last_progress = now;
      }
      if (now - start >= total || now - last_progress >= stall) break;
      state_->drained.wait_for(lock, std::chrono::milliseconds(20));
    }
  }
  const bool drained = state_->in_flight.load() == 0;
  // Drained: the last bytes sit in ZeroMQ's socket buffer, linger lets them reach a live peer.
  socket_.set(zmq::sockopt::linger, drained ? 1000 : 0);
  socket_.close();
  context_.close();  // returns once ZeroMQ freed every message (crediting in_flight)
  closed_ = true;
  return drained;
}

}  // namespace povstream::adaptor
