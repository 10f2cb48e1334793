// The server's assembly of a frame from many ranks' messages: time per frame against the rank count
// (1 to 64 simulated ranks) and the frame's bytes.
//
// R DEALER sockets in this process (one ZeroMQ context with one I/O thread, as cheap a sender as can be)
// are the ranks of one run of a domain NX x NY x 64 cells: each says Hello (rank r of R), rank 0 sends the
// Config, and per frame each rank sends the Payload of its slab of 64/R planes in z (float64, one bulk part)
// and its EndOfFrame, as the adaptor does. The server (`povstream::server::Server`, write=false: it
// gathers, validates and assembles frames but hands none to a writer) runs in a thread. Timed: a batch of
// M frames from the first send until the server has counted all M complete; per frame = batch / M. The
// same bytes from 1 rank and from R ranks differ by what the server does per message and per rank (decode,
// validate, file each patch, complete the frame when its last rank's EndOfFrame arrives), plus the
// senders' own per-message cost, which is the same ZeroMQ path in every case.
// Cases: Assembly/<frame KiB>/<ranks>. Frames rejected or discarded by the server fail the run.
#include <spdlog/spdlog.h>

#include <atomic>
#include <cstring>
#include <memory>
#include <thread>
#include <zmq.hpp>

#include "bench_common.hpp"
#include "wire_frames.hpp"
#include "povstream.pb.h"
#include "povstream/server/server.hpp"

namespace pb = povstream::bench;
namespace wire = povstream::wire;

namespace {

constexpr int kNZ = 64;  // planes: the most ranks a slab decomposition gives
constexpr std::uint64_t kDigest = 11;

// x-y extent of a domain whose float64 field holds `bytes`.
int extent_for(std::size_t bytes) {
  int n = 1;
  while (static_cast<std::size_t>(2 * n) * (2 * n) * kNZ * 8 <= bytes) n *= 2;
  return n;
}

std::string prm_for(int n) {
  return "povray {\n  spacing 1;\n  queue drop;\n  queue_mb 1024;\n"
         "  camera { position L <" +
         std::to_string(n / 2) + ",-200,32>; lookAt L <" + std::to_string(n / 2) + "," +
         std::to_string(n / 2) +
         ",32>; }\n"
         "  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 0..'domainZ'; field FIELD_DENS; "
         "range 0.9..1.1; precision 1; }\n}\n";
}

void BM_Assembly(benchmark::State& state) {
  const std::size_t want_bytes = static_cast<std::size_t>(state.range(0)) << 10;
  const int ranks = static_cast<int>(state.range(1));
  const int n = extent_for(want_bytes);
  const std::size_t frame_bytes = static_cast<std::size_t>(n) * n * kNZ * 8;
  const int planes = kNZ / ranks;
  const std::size_t slab_bytes = frame_bytes / static_cast<std::size_t>(ranks);
  // ~64 MiB per batch, at least 16 and at most 2000 frames.
  const std::size_t m = std::clamp<std::size_t>((std::size_t(64) << 20) / frame_bytes, 16, 2000);

  pb::TempDir dir("assembly");
  const std::string prm_text = prm_for(n);
  const std::string prm = dir.file("assembly.prm", prm_text);
  std::vector<std::uint8_t> bulk(slab_bytes);
  for (std::size_t i = 0; i < bulk.size(); ++i) bulk[i] = static_cast<std::uint8_t>(i * 131);

  pb::ServerThread server(pb::counting_server((dir.path / "out").string()));
  zmq::context_t ctx(1);
  std::vector<zmq::socket_t> rank_sockets;
  const std::uint64_t run_id = 0xa55e0000beefull;
  for (int r = 0; r < ranks; ++r) {
    rank_sockets.emplace_back(ctx, zmq::socket_type::dealer);
    auto& s = rank_sockets.back();
    s.set(zmq::sockopt::sndhwm, 100000);  // as the adaptor's
    s.set(zmq::sockopt::linger, 1000);
    s.connect(server.endpoint());
    s.send(zmq::buffer(pb::hello(run_id, r, ranks, kDigest)), zmq::send_flags::none);
    if (r == 0)
      s.send(zmq::buffer(pb::config(run_id, prm, prm_text, {n, n, kNZ}, kDigest)), zmq::send_flags::none);
  }
  if (!server.wait([&](const auto& c) { return c.messages >= static_cast<std::uint64_t>(ranks) + 1; }, 20))
    return state.SkipWithError("the server did not receive every rank's Hello and the Config");

  // Per rank, its payload header for frame f (only the frame number changes) and its end of frame.
  std::vector<wire::Header> payload(ranks), eof(ranks);
  for (int r = 0; r < ranks; ++r) {
    povstream::config::CellBox slab;
    slab.lo = {1, 1, 1 + r * planes};
    slab.hi = {n, n, (r + 1) * planes};
    payload[r] = pb::payload(run_id, r, slab);
    eof[r] = pb::end_of_frame(run_id, r, kDigest);
  }
  std::uint64_t next_frame = 0;
  std::string buf;
  auto batch = [&] {
    const auto t0 = pb::Clock::now();
    for (std::size_t f = 0; f < m; ++f) {
      const std::uint64_t frame = next_frame + f;
      for (int r = 0; r < ranks; ++r) {
        payload[r].mutable_payload()->set_frame(frame);
        payload[r].SerializeToString(&buf);
        rank_sockets[r].send(zmq::buffer(buf), zmq::send_flags::sndmore);
        zmq::message_t body(bulk.data(), bulk.size(), nullptr, nullptr);  // constant: zero-copy
        rank_sockets[r].send(body, zmq::send_flags::none);
        auto* e = eof[r].mutable_end_of_frame();
        e->set_frame(frame);
        e->set_step(static_cast<std::int64_t>(frame));
        eof[r].SerializeToString(&buf);
        rank_sockets[r].send(zmq::buffer(buf), zmq::send_flags::none);
      }
    }
    next_frame += m;
    const bool ok = server.wait([&](const auto& c) { return c.frames_written >= next_frame; });
    const double t = pb::seconds_since(t0);
    if (!ok) state.SkipWithError("the server did not complete every frame of the batch");
    return t;
  };
  batch();  // warm-up: connections made, buffers allocated
  double total = 0;
  for (auto _ : state) {
    const double t = batch();
    total += t;
    state.SetIterationTime(t);
  }
  const auto c = server.counters();
  const double frames = static_cast<double>(m) * static_cast<double>(state.iterations());
  state.counters["ranks"] = ranks;
  state.counters["frame_KiB"] = frame_bytes / 1024.0;
  state.counters["frames_per_batch"] = static_cast<double>(m);
  state.counters["us_per_frame"] = 1e6 * total / frames;
  state.counters["MBps"] = frame_bytes * frames / total / 1e6;
  state.counters["lost"] = static_cast<double>(c.rejected + c.frames_discarded);
  state.SetBytesProcessed(static_cast<std::int64_t>(frame_bytes * frames));
}

void register_all() {
  for (int kib : {512, 8192})
    for (int ranks : {1, 2, 4, 8, 16, 32, 64})
      benchmark::RegisterBenchmark(("Assembly/" + std::to_string(kib) + "KiB/" + std::to_string(ranks)).c_str(),
                                   BM_Assembly)
          ->Args({kib, ranks})
          ->UseManualTime()
          ->Unit(benchmark::kMicrosecond)
          ->Iterations(3);
}

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);
  register_all();
  pb::TableReporter reporter(
      "The server's assembly of a frame from R ranks' messages (write=false), tcp://127.0.0.1, same process",
      {{"ranks", "ranks", "%.0f"},
       {"frame_KiB", "frame KiB", "%.0f"},
       {"frames_per_batch", "frames/batch", "%.0f"},
       {"us_per_frame", "us/frame", "%.1f"},
       {"MBps", "MB/s", "%.0f"},
       {"lost", "rejected+discarded", "%.0f"}},
      std::vector<pb::Target>{});
  reporter.must_be_zero("lost");
  reporter.note(
      "Each rank sends its z-slab (64/R planes of float64) as one payload and its end of frame; a frame is "
      "complete when every rank's parts arrived. MB = 1e6 B.");
  return pb::run_main(argc, argv, reporter);
}
