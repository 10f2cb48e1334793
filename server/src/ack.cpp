#include "ack.hpp"

#include <spdlog/spdlog.h>

#ifndef POVSTREAM_VERSION
#define POVSTREAM_VERSION "unknown"
#endif

namespace povstream::server {

const std::string& server_name() {
  static const std::string name = std::string("povstream serve ") + POVSTREAM_VERSION + " (protocol " +
                                  std::to_string(wire::VERSION_CURRENT) + ")";
  return name;
}

wire::Header make_ack(std::uint64_t run_id, std::uint32_t rank, std::uint64_t instance, const AckContent& a) {
  wire::Header h;
  h.set_version(wire::VERSION_CURRENT);
  h.set_run_id(run_id);
  h.set_rank(rank);
  auto* ack = h.mutable_ack();
  ack->set_frames_received(a.frames_received);
  ack->set_last_frame(a.last_frame);
  ack->set_bye(a.bye);
  ack->set_resend(a.resend);
  if (!a.redirect.empty()) ack->set_redirect(a.redirect);
  ack->set_server(server_name());
  ack->set_instance(instance);
  return h;
}

bool send_ack(zmq::socket_t& router, std::string_view identity, std::uint64_t run_id, std::uint32_t rank,
              std::uint64_t instance, const AckContent& a) {
  const std::string bytes = make_ack(run_id, rank, instance, a).SerializeAsString();
  try {
    zmq::message_t id(identity.data(), identity.size());
    if (!router.send(id, zmq::send_flags::sndmore | zmq::send_flags::dontwait)) return false;
    router.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
  } catch (const zmq::error_t& e) {
    spdlog::debug("{} to rank {} not sent: {}", a.resend ? "resend request" : "ack", rank, e.what());
    return false;
  }
  return true;
}

}  // namespace povstream::server
