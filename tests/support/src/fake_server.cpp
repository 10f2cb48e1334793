#include "povstream/test/fake_server.hpp"

#include <chrono>
#include <zmq_addon.hpp>

#include "povstream.pb.h"
#include "povstream/test/wire_messages.hpp"

namespace povstream::test {

FakeServer::FakeServer(Answer answer, bool ack_every_frame, const std::string& bind, std::uint64_t instance)
    : answer_(answer),
      every_frame_(ack_every_frame),
      instance_(instance),
      router_(ctx_, zmq::socket_type::router) {
  router_.set(zmq::sockopt::linger, 0);
  router_.bind(bind);
  endpoint_ = router_.get(zmq::sockopt::last_endpoint);
  thread_ = std::thread([this] { loop(); });
}

FakeServer::~FakeServer() {
  stop_ = true;
  thread_.join();
}

std::vector<FakeServer::Message> FakeServer::messages() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return messages_;
}

void FakeServer::redirect(const std::string& endpoint, int hellos, bool with_resend) {
  std::lock_guard<std::mutex> lock(mutex_);
  redirect_ = endpoint;
  redirect_hellos_ = endpoint.empty() ? 0 : hellos;
  redirect_resend_ = with_resend;
}

void FakeServer::loop() {
  while (!stop_) {
    zmq::pollitem_t item{router_.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, std::chrono::milliseconds(60));
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(router_, std::back_inserter(parts), zmq::recv_flags::dontwait)) continue;
    Message m;
    for (std::size_t i = 1; i < parts.size(); ++i) m.push_back(parts[i].to_string());
    wire::Header h;
    if (m.empty() || !h.ParseFromString(m[0])) continue;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      messages_.push_back(m);
    }
    answer(parts[0].to_string(), m[0]);
  }
}

void FakeServer::answer(const std::string& routing_id, const std::string& header) {
  wire::Header h;
  h.ParseFromString(header);
  // As the server counts: frames that arrived whole, never a dropped one.
  if (h.has_end_of_frame() && !h.end_of_frame().dropped())
    ++end_of_frames_, last_frame_ = h.end_of_frame().frame();
  if (answer_ == Answer::Never || (answer_ == Answer::NoBye && h.has_bye())) return;
  auto send = [&](const wire::Header& ack) {
    router_.send(zmq::buffer(routing_id), zmq::send_flags::sndmore);
    router_.send(zmq::buffer(ack.SerializeAsString()));
  };
  if (answer_ == Answer::Restarted && h.has_hello()) heard_.insert(routing_id);
  if (answer_ == Answer::Restarted && !heard_.count(routing_id)) {
    wire::Header ack = header_of_run(h.run_id(), h.rank());
    ack.mutable_ack()->set_resend(true);
    ack.mutable_ack()->set_instance(instance_);
    send(ack);
    return;
  }
  if (!(h.has_hello() || h.has_bye() || (h.has_end_of_frame() && every_frame_))) return;
  wire::Header ack = header_of_run(answer_ == Answer::WrongRun ? h.run_id() + 1 : h.run_id(), h.rank());
  auto* a = ack.mutable_ack();
  a->set_frames_received(end_of_frames_);
  a->set_last_frame(last_frame_);
  a->set_bye(h.has_bye());
  a->set_server("povstream test FakeServer");
  a->set_instance(instance_);
  if (h.has_hello()) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (redirect_hellos_ != 0) {
      a->set_redirect(redirect_);
      a->set_resend(redirect_resend_);
      if (redirect_hellos_ > 0) --redirect_hellos_;
    }
  }
  if (answer_ == Answer::ResendOnce && h.has_end_of_frame() && !resent_) {
    resent_ = true;
    a->set_resend(true);
  }
  send(ack);
}

}  // namespace povstream::test
