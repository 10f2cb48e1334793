#include "courier.hpp"

#include <algorithm>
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
    if (last) return;
    const bool got = receive();
    const bool closing = flushing_.load(std::memory_order_relaxed);
    const bool failing = liveness_.keep_alive(Clock::now(), got, closing);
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
  if (!batch.empty()) liveness_.sent(now);
  for (const Outgoing& m : batch) {
    if (m.opens && route_.moving()) move(now);
    if (m.answered) liveness_.expect_answer(now);
    // From here the message_t objects own the buffers and release them (crediting) when ZeroMQ is done.
    zmq::message_t head(m.header, m.header_size, BufferPool::zmq_free, nullptr);
    std::optional<zmq::message_t> body;
    if (m.bulk) body.emplace(m.bulk, m.bulk_size, BufferPool::zmq_free, nullptr);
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

// Right before the Hello that starts the new connection's stream. The old connection goes first: while
// both exist the DEALER would share messages out between them. Disconnecting drops what ZeroMQ had not
// written to the old server yet (linger 0), which would have discarded it anyway.
void Courier::move(Clock::time_point now) {
  const std::string from = route_.current();
  std::string to = route_.take_move();
  try {
    socket_.disconnect(from);
  } catch (const zmq::error_t&) {
  }
  try {
    socket_.connect(to);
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
