#include "courier.hpp"

#include <algorithm>
#include <new>
#include <optional>

namespace povstream::adaptor {

Courier::Courier(zmq::socket_t& socket, BufferPool& pool, Acks& acks, Liveness& liveness, Route& route,
                 Warn warn)
    : socket_(socket), pool_(pool), acks_(acks), liveness_(liveness), route_(route), warn_(std::move(warn)) {
  queue_.reserve(256);
}

Courier::~Courier() {
  stop();
}

void Courier::start() {
  liveness_.sent(Clock::now());  // the quiet before the first Heartbeat counts from the connect
  thread_ = std::thread([this] { run(); });
}

void Courier::stop() {
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
}

void Courier::run() {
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
    if (last) {
      if (held_) release(Clock::now());
      return;
    }
    const bool got = receive();
    const bool closing = flushing_.load(std::memory_order_relaxed);
    const bool failing = liveness_.keep_alive(Clock::now(), got, closing);
    // Held until the Hello's answer; a server counted gone (server_timeout) will not redirect anyone.
    if (held_ && (got || failing || Clock::now() >= held_->until)) release(Clock::now());
    // Away from the front, a lost server sends the rank back there (also while closing: its Bye then
    // reaches the front); the solver's thread, or close, says the Hello the move waits for.
    if (failing && route_.away() && route_.back_to_front()) pool_.progress().notify();
    period = moved || got || closing ? kCourierPeriod : std::min(period * 2, kCourierIdlePeriod);
    std::this_thread::sleep_for(period);
  }
}

// Returns true if a message arrived. The connection events are read after the messages and before the
// inbox sees them: a message's connection was made before the message came, so the inbox never learns of
// a new server (an Ack asking for the run again) before the reconnection it came on is flagged.
bool Courier::receive() {
  const Acks::Received r = acks_.read(socket_);
  liveness_.watch();
  if (!acks_.hand_over(r)) return false;
  pool_.progress().notify();  // close may be waiting for this answer
  return true;
}

// Nothing may escape the courier thread (an exception there would terminate the solver). A message
// ZeroMQ refuses or fails on is released and counted.
void Courier::deliver(std::vector<Outgoing>& batch, Clock::time_point now) {
  for (const Outgoing& m : batch) {
    if (held_) {
      try {
        held_->messages.push_back(m);
        continue;
      } catch (const std::bad_alloc&) {
        release(now);  // out of memory: what was held goes out now, and so does this
      }
    }
    if (m.opens && route_.moving()) move(now);
    if (m.opens && !route_.away()) {
      try {
        // Copied before the send: from then on ZeroMQ owns the buffer and may release it.
        Held h;
        h.hello.assign(reinterpret_cast<const char*>(m.header), m.header_size);
        h.until = now + kAnswerHold;
        held_ = std::move(h);
        route_.hold();
      } catch (const std::bad_alloc&) {
        // Out of memory: no hold; a redirect is then made at the solver's next Hello.
      }
    }
    send(m, now);
  }
  batch.clear();
}

// The Hello was answered (or kAnswerHold passed, or the courier stops): a redirect in the answer is made
// now, with a copy of the Hello, and the held messages follow it there.
void Courier::release(Clock::time_point now) {
  Held held = std::move(*held_);
  held_.reset();
  route_.release();
  if (route_.moving()) {
    move(now);
    try {
      zmq::message_t hello(held.hello.data(), held.hello.size());  // a copy: not a pooled buffer
      send(hello, nullptr, /*answered=*/true, now);
    } catch (const zmq::error_t&) {
      refused_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  for (const Outgoing& m : held.messages) send(m, now);
}

void Courier::send(const Outgoing& m, Clock::time_point now) {
  // From here the message_t objects own the pooled buffers and release them (crediting) when ZeroMQ is
  // done.
  zmq::message_t head(m.header, m.header_size, BufferPool::zmq_free, nullptr);
  std::optional<zmq::message_t> body;
  if (m.bulk) body.emplace(m.bulk, m.bulk_size, BufferPool::zmq_free, nullptr);
  send(head, body ? &*body : nullptr, m.answered, now);
}

void Courier::send(zmq::message_t& head, zmq::message_t* body, bool answered, Clock::time_point now) {
  liveness_.sent(now);
  if (answered) liveness_.expect_answer(now);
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

// Right before the Hello that starts the new connection's stream. The old connection goes first: while
// both exist the DEALER would share messages out between them. Disconnecting drops what ZeroMQ had not
// written to the old server yet (linger 0), which would have discarded it anyway.
void Courier::move(Clock::time_point now) {
  const std::string from = route_.current();
  const bool redirect = !route_.returning();
  std::string to = route_.take_move();
  try {
    socket_.disconnect(from);
  } catch (const zmq::error_t&) {
  }
  try {
    socket_.connect(to);
    if (redirect) redirects_.fetch_add(1, std::memory_order_relaxed);
  } catch (const zmq::error_t& e) {
    if (warn_) warn_("cannot connect to " + to + " (" + e.what() + "), staying with " + from);
    route_.stay(from);
    to = from;
    try {
      socket_.connect(from);
    } catch (const zmq::error_t&) {
    }
  }
  liveness_.moved(to, now);  // either way a new connection, which the Hello opens
}

}  // namespace povstream::adaptor
