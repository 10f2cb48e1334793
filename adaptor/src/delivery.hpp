#pragma once
// What the server has confirmed to this rank. The server answers each rank on the connection the rank
// opened (an Ack after the rank's Hello, after its Bye, and every so often in between); only its answer
// says a frame arrived: bytes handed to the network may sit in a kernel buffer, or never leave ZeroMQ when
// the peer is not a povstream server at all. Written by the courier thread, read by the solver's.
//
// A server restarted or replaced mid-run is a new server instance (Ack.instance) whose count starts again
// from 0: what the run has delivered is the sum, over the instances it spoke to, of each one's last count.
// A server that does not know the run asks for it again (Ack.resend): the rank then says Hello again.
// A server that sends the rank to another server process (Ack.redirect) hands the endpoint to `follow`;
// the Hello of that move tells the new server the run, so a resend in the same Ack asks for nothing more,
// and the new server's instance is not a restart.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>

namespace povstream::adaptor {

class Delivery {
 public:
  // Called on the courier thread with the normalized endpoint of an Ack.redirect; true if the rank moves
  // there (Sender::redirect). Must be quick and must not throw.
  using Follow = std::function<bool(const std::string& endpoint)>;

  Delivery(std::uint64_t run_id, int rank, Follow follow = {})
      : run_id_(run_id), rank_(static_cast<std::uint32_t>(rank)), follow_(std::move(follow)) {}

  // The courier's inbox (Sender::Inbox): part 0 of a message from the server. Never throws.
  void on_message(const std::uint8_t* data, std::size_t size) noexcept;

  // An Ack of this run has arrived: a povstream server is listening and reads this rank.
  bool answered() const { return answered_.load(std::memory_order_acquire); }
  // The servers' count of this rank's frames that reached them whole (dropped frames never count), added
  // up over the server instances.
  std::uint64_t frames_received() const { return frames_received_.load(std::memory_order_acquire); }
  // Server instances this rank heard from (1 in a run without a server restart).
  std::size_t instances() const;
  // True once after each Ack that asks for the run again (Ack.resend). Cheap when false.
  bool take_resend() { return resend_.load(std::memory_order_relaxed) && resend_.exchange(false); }
  // The rank said Hello again: the requests for it that are still on their way answer messages sent before
  // it (the server answers in order, and answers the Hello itself without one), so they are ignored until
  // the server's next Ack that does not ask.
  void said_hello_again() {
    hello_unanswered_.store(true, std::memory_order_release);
    resend_.store(false, std::memory_order_release);
  }
  // The server answered Bye: it has read everything this rank sent.
  bool bye_answered() const { return bye_.load(std::memory_order_acquire); }
  // Messages from the server that were not an Ack of this run and rank (ignored), and why the first was.
  std::uint64_t ignored() const { return ignored_.load(std::memory_order_acquire); }
  std::string first_ignored() const;
  // The server's name for itself from its first Ack (e.g. "povstream serve 0.3 (protocol 4)").
  std::string server() const;

 private:
  void ignore(const std::string& why);

  const std::uint64_t run_id_;
  const std::uint32_t rank_;
  Follow follow_;
  // The courier's alone: the instance of the server that redirected the rank, until another one speaks
  // (whose instance is new by design, not a restart).
  std::optional<std::uint64_t> moved_from_;
  std::atomic<bool> answered_{false}, bye_{false}, resend_{false}, hello_unanswered_{false};
  std::atomic<std::uint64_t> frames_received_{0}, ignored_{0};
  // The courier's alone: each server instance's highest count, and the instance that spoke last.
  std::map<std::uint64_t, std::uint64_t> received_by_instance_;
  std::uint64_t instance_ = 0;
  mutable std::mutex mutex_;  // the strings, the instances' size
  std::string server_, first_ignored_;
};

}  // namespace povstream::adaptor
