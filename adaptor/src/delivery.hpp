#pragma once
// What the server has confirmed to this rank. The server answers each rank on the connection the rank
// opened (an Ack after the rank's Hello, after its Bye, and every so often in between); only its answer
// says a frame arrived: bytes handed to the network may sit in a kernel buffer, or never leave ZeroMQ when
// the peer is not a povstream server at all. Written by the courier thread, read by the solver's.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>

namespace povstream::adaptor {

class Delivery {
 public:
  Delivery(std::uint64_t run_id, int rank) : run_id_(run_id), rank_(static_cast<std::uint32_t>(rank)) {}

  // The courier's inbox (Sender::Inbox): part 0 of a message from the server. Never throws.
  void on_message(const std::uint8_t* data, std::size_t size) noexcept;

  // An Ack of this run has arrived: a povstream server is listening and reads this rank.
  bool answered() const { return answered_.load(std::memory_order_acquire); }
  // The server's count of this rank's frames that reached it whole (dropped frames never count).
  std::uint64_t frames_received() const { return frames_received_.load(std::memory_order_acquire); }
  // The server answered Bye: it has read everything this rank sent.
  bool bye_answered() const { return bye_.load(std::memory_order_acquire); }
  // Messages from the server that were not an Ack of this run and rank (ignored), and why the first was.
  std::uint64_t ignored() const { return ignored_.load(std::memory_order_acquire); }
  std::string first_ignored() const;
  // The server's name for itself from its first Ack (e.g. "povstream serve 0.3 (protocol 2)").
  std::string server() const;

 private:
  void ignore(const std::string& why);

  const std::uint64_t run_id_;
  const std::uint32_t rank_;
  std::atomic<bool> answered_{false}, bye_{false};
  std::atomic<std::uint64_t> frames_received_{0}, ignored_{0};
  mutable std::mutex mutex_;  // the strings
  std::string server_, first_ignored_;
};

}  // namespace povstream::adaptor
