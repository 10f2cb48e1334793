#include "delivery.hpp"

#include <algorithm>
#include <cstdio>

#include "log.hpp"
#include "povstream.pb.h"
#include "povstream/config/endpoint.hpp"

namespace povstream::adaptor {
namespace {
std::string hex(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}
}  // namespace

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
    const bool first = !answered_.load(std::memory_order_relaxed);
    const bool expected = moved_from_.has_value();  // the server the rank was sent to
    if (moved_from_ && a.instance() != *moved_from_) moved_from_.reset();
    if (!first && !expected && a.instance() != instance_ && !received_by_instance_.count(a.instance()))
      log_info(static_cast<int>(rank_),
               "server restarted or replaced (instance " + hex(a.instance()) + ", was " + hex(instance_) +
                   "): the frames it had not received are lost; its count of this rank's frames starts "
                   "from 0");
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (first) server_ = a.server();
      instance_ = a.instance();
      // Acks come in order on one connection; never let an instance's count go back.
      std::uint64_t& n = received_by_instance_[a.instance()];
      n = std::max<std::uint64_t>(n, a.frames_received());
      std::uint64_t sum = 0;
      for (const auto& [instance, count] : received_by_instance_) sum += count;
      frames_received_.store(sum, std::memory_order_release);
    }
    bool moving = false;
    if (!a.redirect().empty() && follow_) {
      const config::Endpoint to = config::normalize_endpoint(a.redirect());
      if (!to.problem.empty())
        log_warning(static_cast<int>(rank_), "the server's redirect is not followed: " + to.problem);
      else if ((moving = follow_(to.endpoint)))
        moved_from_ = a.instance();
    }
    if (!a.resend())
      hello_unanswered_.store(false, std::memory_order_release);
    else if (!moving && !hello_unanswered_.load(std::memory_order_acquire))
      resend_.store(true, std::memory_order_release);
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

namespace povstream::adaptor {

std::size_t Delivery::instances() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return received_by_instance_.size();
}

}  // namespace povstream::adaptor
