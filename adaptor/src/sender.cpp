#include "sender.hpp"

#include <algorithm>

namespace povstream::adaptor {
namespace {

zmq::socket_t dealer(zmq::context_t& context) {
  zmq::socket_t socket(context, zmq::socket_type::dealer);
  // The byte bound is ours; ZeroMQ's message bound only caps the count of tiny control messages.
  socket.set(zmq::sockopt::sndhwm, 100000);
  socket.set(zmq::sockopt::linger, 0);
  return socket;
}

}  // namespace

Sender::Sender(const std::string& endpoint, std::size_t max_in_flight, Inbox inbox, SocketSetup setup,
               Keepalive keepalive, Warn warn)
    : pool_(max_in_flight),
      context_(1),
      socket_(dealer(context_)),
      acks_(std::move(inbox)),
      liveness_(context_, socket_, endpoint, std::move(keepalive)),
      route_(endpoint),
      courier_(socket_, pool_, acks_, liveness_, route_, std::move(warn)) {
  if (setup) setup(socket_);  // security (CURVE keys) and other options that must precede connect
  socket_.connect(endpoint);
  courier_.start();
}

Sender::~Sender() {
  if (!closed_) flush_and_close(std::chrono::milliseconds(0), std::chrono::milliseconds(0));
}

void Sender::send(Bulk header, Bulk bulk, bool answered) {
  queue(header, bulk, answered, /*opens=*/false);
}

void Sender::send_hello(Bulk header) {
  Bulk none;
  queue(header, none, /*answered=*/true, /*opens=*/true);
}

void Sender::queue(Bulk& header, Bulk& bulk, bool answered, bool opens) {
  Courier::Outgoing m{};
  m.header = pool_.hand_over(header, m.header_size);
  m.bulk = pool_.hand_over(bulk, m.bulk_size);
  m.answered = answered;
  m.opens = opens;
  courier_.hand_over(m);
}

bool Sender::flush_and_close(std::chrono::milliseconds total, std::chrono::milliseconds stall,
                             const std::function<bool()>& done, const std::function<bool()>& again) {
  using clock = std::chrono::steady_clock;
  constexpr auto kTick = std::chrono::milliseconds(20);
  // The courier keeps moving the queue into the socket and reading the peer's answers while we wait.
  courier_.flushing();
  const auto start = clock::now();
  auto last_wake = start;
  clock::duration quiet{0};  // waited without progress, counting only this process's own waiting
  std::size_t last = pool_.in_flight();
  std::uint64_t last_received = received();
  auto finished = [&] { return pool_.in_flight() == 0 && (!done || done()); };
  bool ok = false;
  if (courier_.running()) {
    BufferPool::Progress& progress = pool_.progress();
    std::unique_lock<std::mutex> lock(progress.mutex);
    while (!(ok = finished())) {
      bool moved = false;
      if (again) {
        lock.unlock();  // `again` sends, and ZeroMQ's I/O thread takes this mutex to credit what it sent
        moved = again();
        lock.lock();
        if ((ok = finished())) break;
      }
      const auto now = clock::now();
      const std::size_t cur = pool_.in_flight();
      const std::uint64_t got = received();
      if (cur < last || got != last_received) moved = true;
      last = cur;
      last_received = got;
      const bool peer_may_return = received() > 0 && liveness_.link_down();
      if (moved)
        quiet = clock::duration(0);
      else if (!peer_may_return)
        quiet += std::min<clock::duration>(now - last_wake, 5 * kTick);
      last_wake = now;
      if (now - start >= total || quiet >= stall) break;
      progress.changed.wait_for(lock, kTick);
    }
  }
  // The courier hands over what is still queued, then stops.
  courier_.stop();
  const bool drained = pool_.in_flight() == 0;
  // Drained: the last bytes sit in ZeroMQ's socket buffer, linger lets them reach a live peer.
  socket_.set(zmq::sockopt::linger, drained ? 1000 : 0);
  liveness_.stop_watching();
  socket_.close();
  context_.close();  // returns once ZeroMQ released every message (crediting in_flight)
  closed_ = true;
  return ok && drained;
}

}  // namespace povstream::adaptor
