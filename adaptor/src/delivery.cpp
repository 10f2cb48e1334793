#include "delivery.hpp"

#include "povstream.pb.h"

namespace povstream::adaptor {

void Delivery::on_message(const std::uint8_t* data, std::size_t size) noexcept {
  try {
    wire::Header h;
    if (!h.ParseFromArray(data, static_cast<int>(size))) return ignore("not a povstream header");
    if (h.version() != wire::VERSION_CURRENT)
      return ignore("protocol version " + std::to_string(h.version()) + ", this adaptor speaks " +
                    std::to_string(wire::VERSION_CURRENT));
    if (!h.has_ack()) return ignore("not an Ack");
    if (h.run_id() != run_id_) return ignore("an Ack of another run");
    if (h.rank() != rank_) return ignore("an Ack addressed to rank " + std::to_string(h.rank()));
    const wire::Ack& a = h.ack();
    // Acks come in order on one connection; never let a count go back.
    if (a.frames_received() > frames_received_.load(std::memory_order_relaxed))
      frames_received_.store(a.frames_received(), std::memory_order_release);
    if (!answered_.load(std::memory_order_relaxed)) {
      std::lock_guard<std::mutex> lock(mutex_);
      server_ = a.server();
    }
    answered_.store(true, std::memory_order_release);
    if (a.bye()) bye_.store(true, std::memory_order_release);
  } catch (...) {
    ignored_.fetch_add(1, std::memory_order_release);
  }
}

void Delivery::ignore(const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (first_ignored_.empty()) first_ignored_ = why;
  ignored_.fetch_add(1, std::memory_order_release);
}

std::string Delivery::first_ignored() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return first_ignored_;
}

std::string Delivery::server() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return server_;
}

}  // namespace povstream::adaptor
