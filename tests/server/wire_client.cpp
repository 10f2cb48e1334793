#include "wire_client.hpp"

#include "povstream/test/wire_messages.hpp"

namespace povstream::server::test {

WireClient::WireClient(const std::string& endpoint, std::uint32_t rank, std::uint64_t run_id)
    : dealer_(ctx_, zmq::socket_type::dealer), rank_(rank), run_id_(run_id) {
  dealer_.set(zmq::sockopt::linger, 5000);
  dealer_.set(zmq::sockopt::sndhwm, 100000);
  dealer_.connect(endpoint);
}

wire::Header WireClient::header() const {
  return povstream::test::header_of_run(run_id_, rank_);
}

void WireClient::send(const wire::Header& h) {
  dealer_.send(zmq::buffer(h.SerializeAsString()), zmq::send_flags::none);
}

void WireClient::send(const wire::Header& h, const void* bulk, std::size_t bytes) {
  dealer_.send(zmq::buffer(h.SerializeAsString()), zmq::send_flags::sndmore);
  dealer_.send(zmq::buffer(bulk, bytes), zmq::send_flags::none);
}

void WireClient::hello(std::uint32_t size, std::uint64_t digest) {
  auto h = header();
  h.mutable_hello()->set_size(size);
  h.mutable_hello()->set_host("test");
  h.mutable_hello()->set_config_digest(digest);
  send(h);
}

void WireClient::config(const std::string& text, const std::array<int, 3>& domain, std::uint64_t digest) {
  auto h = header();
  auto* c = h.mutable_config();
  c->set_parameter_path("run.prm");
  c->set_parameter_text(text);
  for (int d : domain) c->add_domain(d);
  c->set_dx(1.0);
  c->set_config_digest(digest);
  send(h);
}

void WireClient::densfield(std::uint64_t frame, std::uint32_t item, std::uint32_t patch,
                           const config::CellBox& b, const std::vector<double>& values) {
  auto h = header();
  auto* p = h.mutable_payload();
  p->set_frame(frame);
  p->set_kind(wire::PAYLOAD_KIND_DENSFIELD);
  p->set_item(item);
  p->set_patch(patch);
  p->set_encoding(wire::ENCODING_RAW);
  p->set_type(wire::VALUE_TYPE_FLOAT64);
  p->set_components(1);
  povstream::test::set_box(*p, b.lo, b.hi);
  send(h, values.data(), values.size() * sizeof(double));
}

void WireClient::end_of_frame(std::uint64_t frame, std::int64_t step, std::uint32_t messages,
                              std::uint64_t digest, bool dropped) {
  auto h = header();
  auto* e = h.mutable_end_of_frame();
  e->set_frame(frame);
  e->set_step(step);
  e->set_messages(messages);
  e->set_dropped(dropped);
  e->set_config_digest(digest);
  send(h);
}

void WireClient::bye(std::uint64_t produced, std::uint64_t sent, std::uint64_t dropped) {
  auto h = header();
  h.mutable_bye()->set_frames_produced(produced);
  h.mutable_bye()->set_frames_sent(sent);
  h.mutable_bye()->set_frames_dropped(dropped);
  send(h);
}

std::optional<wire::Header> WireClient::receive(std::chrono::milliseconds limit) {
  zmq::pollitem_t item{dealer_.handle(), 0, ZMQ_POLLIN, 0};
  if (zmq::poll(&item, 1, limit) <= 0) return std::nullopt;
  zmq::message_t m;
  if (!dealer_.recv(m, zmq::recv_flags::dontwait)) return std::nullopt;
  wire::Header h;
  if (!h.ParseFromArray(m.data(), static_cast<int>(m.size()))) return std::nullopt;
  return h;
}

config::CellBox box(std::array<int, 3> lo, std::array<int, 3> hi) {
  config::CellBox b;
  b.lo = lo;
  b.hi = hi;
  return b;
}

}  // namespace povstream::server::test
