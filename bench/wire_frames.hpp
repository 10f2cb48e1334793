// Hand-made povstream messages, a DEALER that sends them and a Server in a thread: the pieces of the
// benchmarks that feed the server without the adaptor (bench_ingest, bench_curve, bench_assembly), so
// that each of them times the same wire traffic.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <array>
#include <zmq.hpp>

#include "bench_common.hpp"
#include "povstream.pb.h"
#include "povstream/config/povray_config.hpp"
#include "povstream/server/server.hpp"

namespace povstream::bench {

namespace wire = povstream::wire;

inline wire::Header header(std::uint64_t run_id, int rank = 0) {
  wire::Header h;
  h.set_version(wire::VERSION_CURRENT);
  h.set_run_id(run_id);
  h.set_rank(static_cast<std::uint32_t>(rank));
  return h;
}

// Rank `rank` of `size` says Hello.
inline std::string hello(std::uint64_t run_id, int rank, int size, std::uint64_t digest) {
  wire::Header h = header(run_id, rank);
  h.mutable_hello()->set_size(static_cast<std::uint32_t>(size));
  h.mutable_hello()->set_config_digest(digest);
  return h.SerializeAsString();
}

// Rank 0's Config of a run of `domain` cells read from the parameter file `path` (text `text`).
inline std::string config(std::uint64_t run_id, const std::string& path, const std::string& text,
                          const std::array<int, 3>& domain, std::uint64_t digest) {
  wire::Header h = header(run_id, 0);
  auto* c = h.mutable_config();
  c->set_parameter_path(path);
  c->set_parameter_text(text);
  for (int d : domain) c->add_domain(d);
  c->set_dx(1.0);
  c->set_config_digest(digest);
  return h.SerializeAsString();
}

// The Payload header of DensField 0's float64 values in box `b` (its frame still to be set).
inline wire::Header payload(std::uint64_t run_id, int rank, const povstream::config::CellBox& b) {
  wire::Header h = header(run_id, rank);
  auto* p = h.mutable_payload();
  p->set_kind(wire::PAYLOAD_KIND_DENSFIELD);
  p->set_item(0);
  p->set_patch(0);
  p->set_encoding(wire::ENCODING_RAW);
  p->set_type(wire::VALUE_TYPE_FLOAT64);
  p->set_components(1);
  auto* box = p->mutable_box();
  box->set_xlo(b.lo[0]), box->set_ylo(b.lo[1]), box->set_zlo(b.lo[2]);
  box->set_xhi(b.hi[0]), box->set_yhi(b.hi[1]), box->set_zhi(b.hi[2]);
  return h;
}

// The EndOfFrame of a frame of one payload (its frame and step still to be set).
inline wire::Header end_of_frame(std::uint64_t run_id, int rank, std::uint64_t digest) {
  wire::Header h = header(run_id, rank);
  auto* e = h.mutable_end_of_frame();
  e->set_messages(1);
  e->set_config_digest(digest);
  return h;
}

inline std::string patch_header(std::uint64_t run_id, std::uint64_t frame, const povstream::config::CellBox& b) {
  wire::Header h = payload(run_id, 0, b);
  h.mutable_payload()->set_frame(frame);
  return h.SerializeAsString();
}

inline std::string eof_header(std::uint64_t run_id, std::uint64_t frame, std::uint64_t digest) {
  wire::Header h = end_of_frame(run_id, 0, digest);
  h.mutable_end_of_frame()->set_frame(frame);
  h.mutable_end_of_frame()->set_step(static_cast<std::int64_t>(frame));
  return h.SerializeAsString();
}

// A DEALER as the adaptor's (same high-water mark and linger); `setup` sets further options (CURVE keys)
// before it connects.
class Dealer {
 public:
  explicit Dealer(const std::string& endpoint, const std::function<void(zmq::socket_t&)>& setup = {})
      : socket_(ctx_, zmq::socket_type::dealer) {
    socket_.set(zmq::sockopt::sndhwm, 100000);
    socket_.set(zmq::sockopt::linger, 1000);
    if (setup) setup(socket_);
    socket_.connect(endpoint);
  }
  void send(const std::string& header) { socket_.send(zmq::buffer(header), zmq::send_flags::none); }
  void send(const std::string& header, const void* bulk, std::size_t n) {
    socket_.send(zmq::buffer(header), zmq::send_flags::sndmore);
    zmq::message_t body(const_cast<void*>(bulk), n, nullptr, nullptr);  // constant: zero-copy, never freed
    socket_.send(body, zmq::send_flags::none);
  }

 private:
  zmq::context_t ctx_{1};
  zmq::socket_t socket_;
};

// Serve options of a server on loopback that gathers and assembles frames but writes none.
inline povstream::server::ServeOptions counting_server(const std::string& out) {
  povstream::server::ServeOptions o;
  o.listen = "tcp://127.0.0.1:*";
  o.out = out;
  o.write = false;
  return o;
}

// A Server in a thread, stopped and joined when this goes.
class ServerThread {
 public:
  explicit ServerThread(const povstream::server::ServeOptions& o)
      : server_(std::make_unique<povstream::server::Server>(o)), endpoint_(server_->bound_endpoint()) {
    thread_ = std::thread([this] { server_->run(stop_); });
  }
  ~ServerThread() {
    stop_ = true;
    thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }
  povstream::server::ServeCounters counters() const { return server_->counters(); }
  // Waits until `pred(counters())`; false after `limit` seconds.
  template <class Pred>
  bool wait(Pred pred, double limit = 60.0) const {
    const auto t0 = Clock::now();
    while (!pred(counters())) {
      if (seconds_since(t0) > limit) return false;
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
    return true;
  }

 private:
  std::unique_ptr<povstream::server::Server> server_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace povstream::bench
