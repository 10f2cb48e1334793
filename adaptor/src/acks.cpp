#include "acks.hpp"

namespace povstream::adaptor {

Acks::Received Acks::read(zmq::socket_t& socket) {
  constexpr int kMaxPerWakeUp = 256;
  Received r;
  try {
    zmq::message_t part;
    for (int i = 0; i < kMaxPerWakeUp && socket.recv(part, zmq::recv_flags::dontwait); ++i) {
      const bool first = !more_;
      more_ = part.more();
      if (first && inbox_) r.firsts.push_back(std::move(part));
      if (!more_) ++r.complete;
    }
  } catch (const zmq::error_t&) {
  }
  return r;
}

bool Acks::hand_over(const Received& r) {
  for (const zmq::message_t& m : r.firsts) {
    try {
      inbox_(m.data<std::uint8_t>(), m.size());
    } catch (...) {
    }
  }
  if (r.complete == 0) return false;
  received_.fetch_add(r.complete, std::memory_order_release);
  return true;
}

}  // namespace povstream::adaptor
