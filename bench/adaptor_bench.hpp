#pragma once
// What the two adaptor benchmarks (bench_adaptor, bench_solver_frame) share: the server's side of the
// socket in a child process, the parameter file of their one DensField, and one timed frame of the real
// adaptor.
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <iterator>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "bench_common.hpp"
#include "povstream.pb.h"
#include "povstream/adaptor.hpp"

namespace povstream::bench {

// The server's side, in a child process of its own, as the server is in a real run: receiving in the
// solver's process would charge the solver for the receiver's work (a receiver's munmap of a 2 MiB
// message interrupts every CPU running the process to flush its TLB). A ROUTER that counts the bulk bytes
// into shared memory and acknowledges as a povstream server does (after Hello, after Bye, and at most every
// 250 ms while frames arrive), so the adaptor's courier reads Acks as in a run and close is confirmed.
// Forked first thing in main, before any thread exists.
class Drain {
 public:
  void start() {
    void* shared = mmap(nullptr, 4096, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (shared == MAP_FAILED) throw std::runtime_error("drain: mmap failed");
    bulk_bytes_ = new (shared) std::atomic<std::uint64_t>(0);
    port_ = new (static_cast<char*>(shared) + 64) std::atomic<int>(0);
    child_ = fork();
    if (child_ < 0) throw std::runtime_error("drain: fork failed");
    if (child_ == 0) loop();  // never returns
    while (port_->load() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (port_->load() < 0) throw std::runtime_error("drain: the child could not bind");
    endpoint_ = "tcp://127.0.0.1:" + std::to_string(port_->load());
  }
  ~Drain() {
    if (child_ > 0) {
      kill(child_, SIGTERM);
      waitpid(child_, nullptr, 0);
    }
  }
  const std::string& endpoint() const { return endpoint_; }
  std::uint64_t bulk_bytes() const { return bulk_bytes_->load(std::memory_order_acquire); }

 private:
  [[noreturn]] void loop() {
    prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlive the benchmark
    try {
      zmq::context_t ctx(1);
      zmq::socket_t router(ctx, zmq::socket_type::router);
      router.set(zmq::sockopt::rcvhwm, 100000);
      router.set(zmq::sockopt::linger, 0);
      router.bind("tcp://127.0.0.1:*");
      const std::string ep = router.get(zmq::sockopt::last_endpoint);
      port_->store(std::stoi(ep.substr(ep.rfind(':') + 1)));
      std::uint64_t end_of_frames = 0;
      auto last_ack = std::chrono::steady_clock::now();
      povstream::wire::Header h, ack;
      for (;;) {
        std::vector<zmq::message_t> parts;  // routing id, header, bulk
        if (!zmq::recv_multipart(router, std::back_inserter(parts)) || parts.size() < 2) continue;
        std::uint64_t n = 0;
        for (std::size_t i = 2; i < parts.size(); ++i) n += parts[i].size();
        bulk_bytes_->fetch_add(n, std::memory_order_release);
        if (!h.ParseFromArray(parts[1].data(), static_cast<int>(parts[1].size()))) continue;
        if (h.has_end_of_frame() && !h.end_of_frame().dropped()) ++end_of_frames;  // as the server counts
        const auto now = std::chrono::steady_clock::now();
        if (!(h.has_hello() || h.has_bye() ||
              (h.has_end_of_frame() && now - last_ack >= std::chrono::milliseconds(250))))
          continue;
        last_ack = now;
        ack.set_version(povstream::wire::VERSION_CURRENT);
        ack.set_run_id(h.run_id());
        ack.set_rank(h.rank());
        ack.mutable_ack()->set_frames_received(end_of_frames);
        ack.mutable_ack()->set_bye(h.has_bye());
        router.send(parts[0], zmq::send_flags::sndmore);
        router.send(zmq::buffer(ack.SerializeAsString()));
      }
    } catch (...) {
      port_->store(-1);
    }
    _exit(1);
  }
  std::atomic<std::uint64_t>* bulk_bytes_ = nullptr;
  std::atomic<int>* port_ = nullptr;
  pid_t child_ = -1;
  std::string endpoint_;
};

inline Drain& drain() {
  static Drain d;
  return d;
}

// A povray block with one DensField of `field` over the whole x-y extent and z range `z` (a range in L
// units: "0..'domainZ'" or a slice "32..32"), written every step, never blocking (queue drop, 512 MiB).
inline std::string densfield_prm(const std::string& field, const std::string& z, const std::string& range) {
  return "povray {\n  spacing 1;\n  queue drop;\n  queue_mb 512;\n  close_timeout 10;\n"
         "  camera { position L <32,-100,32>; lookAt L <32,32,32>; }\n"
         "  DensField { x L 0..'domainX'; y L 0..'domainY'; z L " +
         z + "; field " + field + "; range " + range + "; precision 1; }\n}\n";
}

// A serial adaptor on a domain of n^3 cells, streaming to the drain.
inline std::unique_ptr<povstream::Adaptor> open_adaptor(const std::string& parameter_file, int n) {
  povstream::AdaptorOptions o;
  o.parameter_file = parameter_file;
  o.domain = {n, n, n};
  o.endpoint = drain().endpoint();
  return povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
}

// One frame as a solver writes it: begin_frame + put_field + end_frame, timed on the calling thread.
struct TimedFrame {
  double seconds = 0;
  bool dropped = false;
  std::uint64_t sent = 0;  // bulk bytes this frame shipped
};
inline TimedFrame timed_frame(povstream::Adaptor& a, std::int64_t step, const char* field,
                              const povstream_patch& patch) {
  const auto before = a.stats().bytes_sent;
  const auto t0 = Clock::now();
  a.begin_frame(step);
  a.put_field(field, patch);
  const auto status = a.end_frame();
  TimedFrame f;
  f.seconds = seconds_since(t0);
  f.dropped = status == povstream::FrameStatus::Dropped;
  f.sent = a.stats().bytes_sent - before;
  return f;
}
}  // namespace povstream::bench
