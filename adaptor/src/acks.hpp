#pragma once
// What the server sends back (its Acks): read by the courier, which alone owns the socket, without
// waiting, a bounded number per wake-up, and part 0 of each message handed to the inbox (Delivery reads
// the Acks themselves). Reading and handing over are two steps so that the courier can read the socket's
// connection events between them (Courier::receive).
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>
#include <zmq.hpp>

namespace povstream::adaptor {

class Acks {
 public:
  // Called on the courier thread with part 0 of every message the peer sends (further parts are
  // skipped). Must be quick and must not throw.
  using Inbox = std::function<void(const std::uint8_t* data, std::size_t size)>;

  // What one wake-up read: part 0 of each message (when there is an inbox) and the messages completed.
  struct Received {
    std::vector<zmq::message_t> firsts;
    std::uint64_t complete = 0;
  };

  explicit Acks(Inbox inbox) : inbox_(std::move(inbox)) {}
  Acks(const Acks&) = delete;
  Acks& operator=(const Acks&) = delete;

  // Courier thread: reads what the peer sent, without waiting. A bounded number per wake-up, so a peer
  // that floods us cannot keep the courier from sending.
  Received read(zmq::socket_t& socket);
  // Courier thread: hands what `read` read to the inbox and counts it. True if a message arrived.
  bool hand_over(const Received& r);

  // Messages received from the peer (handed to the inbox).
  std::uint64_t received() const { return received_.load(std::memory_order_acquire); }

 private:
  Inbox inbox_;
  bool more_ = false;  // the courier is inside a multipart message it receives
  std::atomic<std::uint64_t> received_{0};
};

}  // namespace povstream::adaptor
