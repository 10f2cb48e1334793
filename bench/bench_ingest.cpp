// Table 2: the server's ingest rate against raw ZeroMQ DEALER/ROUTER of the same message sizes.
//
// Everything runs in this process over tcp://127.0.0.1, one batch of M frames at a time; a frame carries one
// bulk part of N bytes (4 KiB to 1 MiB, a factor 4 apart). Per iteration, in an order shuffled every iteration:
//   raw      a DEALER socket (as the adaptor's) sends M multipart messages [header ~50 B, bulk N B] to a
//            ROUTER socket (as the server's) whose thread only receives them. Rate: first send -> last
//            message received.
//   raw+eof  the same, plus the ~30 B end-of-frame message povstream sends after each payload: exactly the
//            message sequence of the next row, so it isolates what the server does with it.
//   server   the same DEALER code sends real povstream frames (wire v2: Hello and Config once, then per
//            frame a Payload header + bulk and an EndOfFrame) to a povstream::server::Server with
//            write=false (gather only; it still sends its Acks). Rate: first send -> the server has
//            counted all M frames as complete.
//   adaptor  the real Adaptor (SerialComm) streams M frames of a block whose DensField box holds exactly
//            N bytes to another Server (write=false): end to end, including the adaptor's copy of the box.
// The bulk parts of the DEALER rows are zero-copy views of one buffer (ZeroMQ's constant messages), so the
// sender costs the same in the raw and server rows.
#include <spdlog/spdlog.h>

#include <atomic>
#include <cstring>
#include <memory>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "bench_common.hpp"
#include "wire_frames.hpp"
#include "povstream.pb.h"
#include "povstream/adaptor.hpp"
#include "povstream/config/povray_config.hpp"
#include "povstream/server/server.hpp"

namespace pb = povstream::bench;

namespace {

constexpr std::array<int, 3> kDomain{128, 128,
                                     64};  // 1 Mi cells; a patch is the box x 1..128, y 1..ny, z 1..nz

// The patch box of n_bytes of float64: whole x rows, then whole xy planes.
povstream::config::CellBox patch_box(std::size_t n_bytes) {
  const std::int64_t cells = static_cast<std::int64_t>(n_bytes / 8);
  povstream::config::CellBox b;
  b.lo = {1, 1, 1};
  const std::int64_t plane = kDomain[0] * kDomain[1];
  if (cells <= plane)
    b.hi = {kDomain[0], static_cast<int>(cells / kDomain[0]), 1};
  else
    b.hi = {kDomain[0], kDomain[1], static_cast<int>(cells / plane)};
  return b;
}

std::string prm_for(const povstream::config::CellBox& b) {
  return "povray {\n  spacing 1;\n  queue drop;\n  queue_mb 1024;\n  close_timeout 20;\n"
         "  camera { position L <64,-200,32>; lookAt L <64,64,32>; }\n"
         "  DensField { x L 0.." +
         std::to_string(b.hi[0]) + "; y L 0.." + std::to_string(b.hi[1]) + "; z L 0.." +
         std::to_string(b.hi[2]) + "; field FIELD_DENS; range 0.9..1.1; precision 1; }\n}\n";
}

// Frames per batch: 16000 small frames, else ~128 MiB of bulk and at least 256 frames (a batch ~0.1-0.2 s).
std::size_t frames_for(std::size_t n_bytes) {
  return std::clamp<std::size_t>((std::size_t(128) << 20) / n_bytes, 256, 16000);
}

// ---- raw ZeroMQ ----------------------------------------------------------------------------------------

class RawPull {
 public:
  RawPull() : pull_(ctx_, zmq::socket_type::router) {
    pull_.set(zmq::sockopt::rcvhwm, 10000);  // as the server's ROUTER socket
    pull_.set(zmq::sockopt::rcvtimeo, 50);
    pull_.set(zmq::sockopt::linger, 0);
    pull_.bind("tcp://127.0.0.1:*");
    endpoint_ = pull_.get(zmq::sockopt::last_endpoint);
    thread_ = std::thread([this] {
      while (!stop_.load()) {
        std::vector<zmq::message_t> parts;
        if (zmq::recv_multipart(pull_, std::back_inserter(parts)))
          messages_.fetch_add(1, std::memory_order_release);
      }
    });
  }
  ~RawPull() {
    stop_ = true;
    thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }
  std::uint64_t messages() const { return messages_.load(std::memory_order_acquire); }

 private:
  zmq::context_t ctx_{1};
  zmq::socket_t pull_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> messages_{0};
  std::thread thread_;
};

void BM_Ingest(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  const std::size_t m = frames_for(n);
  const auto box = patch_box(n);
  pb::TempDir dir("ingest");
  const std::string prm_text = prm_for(box);
  const std::string prm = dir.file("ingest.prm", prm_text);
  std::vector<std::uint8_t> bulk(n);
  for (std::size_t i = 0; i < n; ++i) bulk[i] = static_cast<std::uint8_t>(i * 131);

  // Raw DEALER/ROUTER.
  RawPull raw_pull;
  pb::Dealer raw_push(raw_pull.endpoint());
  std::uint64_t raw_expected = 0;

  // Hand-made povstream frames into server A.
  pb::ServerThread server_a(pb::counting_server((dir.path / "out-a").string()));
  pb::Dealer push_a(server_a.endpoint());
  const std::uint64_t run_id = 0x5eed0000beefull, digest = 7;
  push_a.send(pb::hello(run_id, 0, 1, digest));
  push_a.send(pb::config(run_id, prm, prm_text, kDomain, digest));
  if (!server_a.wait([](const auto& c) { return c.messages >= 2; }, 10))
    return state.SkipWithError("server A did not receive hello and config");
  std::uint64_t frame_a = 0;

  // The real adaptor into server B.
  pb::ServerThread server_b(pb::counting_server((dir.path / "out-b").string()));
  std::vector<double> field(static_cast<std::size_t>(kDomain[0]) * kDomain[1] * kDomain[2], 1.0);
  povstream::AdaptorOptions ao;
  ao.parameter_file = prm;
  ao.domain = kDomain;
  ao.endpoint = server_b.endpoint();
  auto adaptor = povstream::Adaptor::open(ao, std::make_unique<povstream::adaptor::SerialComm>());
  povstream_patch patch;
  const int lo[3] = {1, 1, 1}, hi[3] = {kDomain[0], kDomain[1], kDomain[2]};
  povstream_patch_contiguous(&patch, lo, hi, 0, field.data(), POVSTREAM_FLOAT64, 1, 1);
  std::uint64_t frame_b = 0, drops = 0;

  auto run_raw = [&](bool with_eof) {
    const auto t0 = pb::Clock::now();
    for (std::size_t f = 0; f < m; ++f) {
      raw_push.send(pb::patch_header(run_id, frame_a + f, box), bulk.data(), n);
      if (with_eof) raw_push.send(pb::eof_header(run_id, frame_a + f, digest));
    }
    raw_expected += with_eof ? 2 * m : m;
    while (raw_pull.messages() < raw_expected) std::this_thread::sleep_for(std::chrono::microseconds(100));
    return pb::seconds_since(t0);
  };
  auto run_server = [&] {
    const auto t0 = pb::Clock::now();
    for (std::size_t f = 0; f < m; ++f) {
      push_a.send(pb::patch_header(run_id, frame_a + f, box), bulk.data(), n);
      push_a.send(pb::eof_header(run_id, frame_a + f, digest));
    }
    frame_a += m;
    const bool ok = server_a.wait([&](const auto& c) { return c.frames_written >= frame_a; });
    const double t = pb::seconds_since(t0);
    if (!ok) state.SkipWithError("server A did not complete its frames");
    return t;
  };
  auto run_adaptor = [&] {
    const auto t0 = pb::Clock::now();
    for (std::size_t f = 0; f < m; ++f) {
      adaptor->begin_frame(static_cast<std::int64_t>(frame_b + f));
      adaptor->put_field("FIELD_DENS", patch);
      drops += adaptor->end_frame() == povstream::FrameStatus::Dropped;
    }
    frame_b += m;
    const std::uint64_t want = frame_b - drops;
    const bool ok = server_b.wait([&](const auto& c) { return c.frames_written >= want; });
    const double t = pb::seconds_since(t0);
    if (!ok) state.SkipWithError("server B did not complete its frames");
    return t;
  };
  // Warm-up: connections established, buffers allocated.
  run_raw(true), run_server(), run_adaptor();

  double t_raw = 0, t_raw_eof = 0, t_server = 0, t_adaptor = 0;
  std::uint64_t it = 0;
  pb::Order<4> order;
  for (auto _ : state) {
    double ts = 0;
    for (int row : order.next()) switch (row) {
        case 0:
          t_raw += run_raw(false);
          break;
        case 1:
          t_raw_eof += run_raw(true);
          break;
        case 2:
          ts = run_server();
          break;
        default:
          t_adaptor += run_adaptor();
          break;
      }
    ++it;
    t_server += ts;
    state.SetIterationTime(ts);
  }
  adaptor->close();
  const auto ca = server_a.counters(), cb = server_b.counters();
  const double frames = static_cast<double>(m * it);
  const double bytes = frames * static_cast<double>(n);
  state.counters["frames_per_batch"] = static_cast<double>(m);
  state.counters["raw_MBps"] = bytes / t_raw / 1e6;
  state.counters["raw_eof_MBps"] = bytes / t_raw_eof / 1e6;
  state.counters["server_MBps"] = bytes / t_server / 1e6;
  state.counters["adaptor_MBps"] = bytes / t_adaptor / 1e6;
  state.counters["raw_kfps"] = frames / t_raw / 1e3;
  state.counters["server_kfps"] = frames / t_server / 1e3;
  state.counters["x_raw"] = t_raw / t_server;  // server rate / raw rate
  state.counters["x_raw_eof"] = t_raw_eof / t_server;
  state.counters["x_adaptor"] = t_raw / t_adaptor;  // adaptor->server rate / raw rate
  state.counters["drops"] = static_cast<double>(drops);
  state.counters["lost"] =
      static_cast<double>(ca.rejected + ca.frames_discarded + cb.rejected + cb.frames_discarded);
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}

}  // namespace

BENCHMARK(BM_Ingest)
    ->Name("Ingest/bulk_bytes")
    ->Arg(4 << 10)
    ->Arg(16 << 10)
    ->Arg(64 << 10)
    ->Arg(256 << 10)
    ->Arg(1 << 20)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);
  pb::TableReporter reporter(
      "Server ingest (write=false) vs raw ZeroMQ DEALER/ROUTER, tcp://127.0.0.1, same process",
      {{"frames_per_batch", "frames/batch", "%.0f"},
       {"raw_kfps", "raw kframes/s", "%.1f"},
       {"server_kfps", "server kframes/s", "%.1f"},
       {"raw_MBps", "raw MB/s", "%.0f"},
       {"raw_eof_MBps", "raw+eof MB/s", "%.0f"},
       {"server_MBps", "server MB/s", "%.0f"},
       {"adaptor_MBps", "adaptor->server MB/s", "%.0f"},
       {"x_raw_eof", "server / raw+eof", "%.2f"},
       {"x_adaptor", "adaptor->server / raw", "%.2f"},
       {"drops", "drops", "%.0f"},
       {"lost", "rejected+discarded", "%.0f"}},
      {{"x_raw", "server / raw", false, 0.8}});
  reporter.must_be_zero("drops");
  reporter.must_be_zero("lost");
  reporter.note(
      "Rates count bulk bytes (MB = 1e6 B); one frame = one bulk part. raw: 1 message per frame; raw+eof and "
      "server: 2 (payload + end-of-frame).");
  return pb::run_main(argc, argv, reporter);
}
