// The frame rate the server sustains on the free surface while frames keep arriving: one rank (a raw
// DEALER) sends F frames of a dam-like N^3 fill field as the adaptor encodes them (the bands are encoded
// beforehand, so the rank costs the server's CPUs nothing but the socket), back to back; the real server
// (in this process, `writers` writer threads) rebuilds each frame's volume, meshes it and writes
// dat/FreeSurface_<frame>.inc. Printed: the sustained rate (frames written per second, from the first
// message sent to the last frame written), and the FreeSurface stage's parts for one frame on one thread.
//
//   bench_surface_stage [N] [FRAMES] [WRITERS] [OUT_DIR]     (default: 256 24 2 /tmp/povstream-bench-surface)
#include "povstream/server/stages/surface_stage.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "dam_field.hpp"
#include "povstream.pb.h"
#include "povstream/mesh/marching_cubes.hpp"
#include "povstream/scene/freesurface.hpp"
#include "povstream/server/server.hpp"
#include "povstream/wire/cell_mask.hpp"
#include "surface.hpp"

namespace fs = std::filesystem;
namespace wire = povstream::wire;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::uint64_t kRun = 0xbe4c, kDigest = 0xbe4c5;

struct Part {
  wire::Header h;
  std::string bulk;
};

// The frame's payloads as put_fill_levels makes them for one block covering the domain.
std::vector<Part> encode(const std::vector<float>& f, int n, std::uint64_t frame) {
  povstream::config::CellBox b;
  b.hi = {n, n, n};
  const povstream_patch p = povstream::bench::cube_patch(f, n, b);
  povstream::adaptor::SurfaceBand band;
  povstream::adaptor::classify_band(p, b, {n, n, n}, 0.5, false, band);
  std::vector<Part> out;
  auto head = [&](wire::SurfacePart s) {
    Part q;
    q.h.set_version(wire::VERSION_CURRENT);
    q.h.set_run_id(kRun);
    auto* w = q.h.mutable_payload();
    w->set_frame(frame);
    w->set_kind(wire::PAYLOAD_KIND_SURFACE);
    w->set_sub(s);
    w->set_components(1);
    return q;
  };
  for (auto [m, s] :
       {std::pair{&band.liquid, wire::SURFACE_PART_LIQUID}, {&band.band, wire::SURFACE_PART_BAND}}) {
    std::vector<std::uint8_t> enc;
    const auto e = wire::encode_cell_mask(m->data(), m->size(), enc);
    Part q = head(s);
    auto* w = q.h.mutable_payload();
    w->set_encoding(e);
    w->set_type(wire::VALUE_TYPE_UINT8);
    auto* bx = w->mutable_box();
    bx->set_xlo(1), bx->set_ylo(1), bx->set_zlo(1), bx->set_xhi(n), bx->set_yhi(n), bx->set_zhi(n);
    w->set_digest(wire::cell_mask_digest(e, enc.data(), enc.size()));
    q.bulk.assign(enc.begin(), enc.end());
    out.push_back(q);
  }
  Part v = head(wire::SURFACE_PART_VALUES);
  v.h.mutable_payload()->set_encoding(wire::ENCODING_RAW);
  v.h.mutable_payload()->set_type(wire::VALUE_TYPE_FLOAT32);
  v.h.mutable_payload()->set_records(band.band_cells);
  v.bulk.resize(band.band_cells * 4);
  povstream::adaptor::gather_band_values(p, b, band.band, v.bulk.data());
  out.push_back(v);
  return out;
}

void send(zmq::socket_t& s, const wire::Header& h, const std::string& bulk, bool with_bulk) {
  const std::string head = h.SerializeAsString();
  s.send(zmq::buffer(head), with_bulk ? zmq::send_flags::sndmore : zmq::send_flags::none);
  if (with_bulk) s.send(zmq::buffer(bulk));
}

// CPU seconds this process has used (every thread): on a loaded machine the frame rate measures the
// neighbours too, the CPU time per frame does not.
double cpu_seconds() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 256;
  const int frames = argc > 2 ? std::atoi(argv[2]) : 24;
  const int writers = argc > 3 ? std::atoi(argv[3]) : 2;
  const fs::path out = argc > 4 ? argv[4] : "/tmp/povstream-bench-surface";
  constexpr int kDistinct = 4;  // distinct fields, sent in turn
  std::vector<std::vector<float>> fields;
  for (int d = 0; d < kDistinct; ++d) fields.push_back(povstream::bench::dam(n, 0.1 + 0.2 * d));
  std::vector<std::vector<Part>> encoded;
  std::size_t bytes = 0;
  for (int fr = 0; fr < frames; ++fr) {
    encoded.push_back(encode(fields[fr % kDistinct], n, std::uint64_t(fr)));
    for (const Part& p : encoded.back()) bytes += p.bulk.size();
  }

  // The stage's parts for one frame, one thread.
  {
    povstream::server::RunConfig run;
    run.domain.cells = {n, n, n};
    povstream::server::CompleteFrame cf;
    for (const Part& p : encoded[0]) {
      povstream::server::Payload q;
      q.kind = povstream::server::PayloadKind::Surface;
      q.sub = int(p.h.payload().sub());
      q.encoding = int(p.h.payload().encoding());
      q.gridded = p.h.payload().has_box();
      q.type = q.gridded ? povstream::server::ValueType::UInt8 : povstream::server::ValueType::Float32;
      if (q.gridded) q.box.hi = {n, n, n};
      q.records = p.h.payload().records();
      q.bulk = std::make_shared<zmq::message_t>(p.bulk.data(), p.bulk.size());
      cf.payloads[q.kind].push_back(std::move(q));
    }
    std::vector<std::string> problems;
    const auto t0 = Clock::now();
    const auto vol = povstream::server::stages::rebuild_fill_levels(run, cf, problems);
    const auto t1 = Clock::now();
    const auto m = povstream::server::stages::mesh_fill_levels(vol, 0.5);
    const auto t2 = Clock::now();
    const std::string text = povstream::scene::freesurface_mesh_inc(
        0, 0.5, m.triangles.size(), m.vertices.size(), povstream::mesh::mesh2_sdl(m));
    const auto t3 = Clock::now();
    std::printf(
        "one frame, one thread: rebuild %.1f ms, mesh %.1f ms (%zu triangles), mesh2 text %.1f ms "
        "(%.1f MB)\n",
        1e3 * seconds(t0, t1), 1e3 * seconds(t1, t2), m.triangles.size(), 1e3 * seconds(t2, t3),
        text.size() / 1e6);
  }

  fs::remove_all(out);
  povstream::server::ServeOptions o;
  o.listen = "tcp://127.0.0.1:*";
  o.out = out.string();
  o.exit_after_run = true;
  o.writers = writers;
  povstream::server::Server server(o);
  std::atomic<bool> stop{false};
  std::atomic<int> rc{-2};
  std::thread t([&] { rc = server.run(stop); });

  zmq::context_t ctx(1);
  zmq::socket_t dealer(ctx, zmq::socket_type::dealer);
  dealer.set(zmq::sockopt::linger, 5000);
  dealer.connect(server.bound_endpoint());
  wire::Header h;
  h.set_version(wire::VERSION_CURRENT);
  h.set_run_id(kRun);
  h.mutable_hello()->set_size(1);
  h.mutable_hello()->set_config_digest(kDigest);
  send(dealer, h, "", false);
  wire::Header c;
  c.set_version(wire::VERSION_CURRENT);
  c.set_run_id(kRun);
  auto* cfg = c.mutable_config();
  cfg->set_parameter_text("povray { }\nfreesurface { smoothsurface 0.5; }\n");
  for (int a = 0; a < 3; ++a) cfg->add_domain(n);
  cfg->set_dx(1);
  cfg->set_config_digest(kDigest);
  send(dealer, c, "", false);

  const auto start = Clock::now();
  const double cpu0 = cpu_seconds();
  for (int fr = 0; fr < frames; ++fr) {
    for (const Part& p : encoded[fr]) send(dealer, p.h, p.bulk, true);
    wire::Header e;
    e.set_version(wire::VERSION_CURRENT);
    e.set_run_id(kRun);
    auto* eof = e.mutable_end_of_frame();
    eof->set_frame(fr);
    eof->set_step(fr);
    eof->set_messages(std::uint32_t(encoded[fr].size()));
    eof->set_config_digest(kDigest);
    send(dealer, e, "", false);
  }
  const auto sent = Clock::now();
  wire::Header bye;
  bye.set_version(wire::VERSION_CURRENT);
  bye.set_run_id(kRun);
  bye.mutable_bye()->set_frames_produced(frames);
  bye.mutable_bye()->set_frames_sent(frames);
  send(dealer, bye, "", false);
  while (server.counters().frames_written < std::uint64_t(frames) && rc == -2)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  const auto done = Clock::now();
  const double cpu = cpu_seconds() - cpu0;
  t.join();
  std::printf(
      "%d frames of %d^3 (%.1f MB of bands, %.3f of dense), %d writers: sent in %.2f s, written in "
      "%.2f s: %.2f frames/s sustained; %.2f CPU s per frame (ingest, writers, ZeroMQ)\n",
      frames, n, bytes / 1e6, double(bytes) / (double(frames) * n * n * n * 4), writers, seconds(start, sent),
      seconds(start, done), frames / seconds(start, done), cpu / frames);
  fs::remove_all(out);
  return rc == 0 ? 0 : 1;
}
