// docs/BENCHMARKS.md, "CURVE against plaintext" (make report ONLY=curve): what CURVE (encryption and
// authentication, serve --key) costs against plaintext
// on the ingest path, at 4 KiB, 64 KiB and 1 MiB messages.
//
// Everything runs in this process over tcp://127.0.0.1, one batch of M frames at a time, four rows in an
// order shuffled every iteration (so load on the machine hits them alike):
//   server plain / server curve  a DEALER (as the adaptor's) sends M povstream frames (a Payload header +
//       a bulk part of N bytes, and an EndOfFrame) to a povstream::server::Server with write=false; the
//       curve row's DEALER and server use CURVE keys and the server admits the DEALER's key through its
//       ZAP handler. Rate: first send -> the server has counted all M frames as complete.
//   adaptor plain / adaptor curve  the real Adaptor (SerialComm) streams M frames of a DensField box of N
//       bytes to another Server, plaintext or with server_key and client_key. Rate as above; and the time
//       the solver's thread spends in the adaptor's calls per frame (CURVE's work is on ZeroMQ's I/O
//       threads, so this should not change).
// The helpers are those of bench_ingest.cpp (the same messages), repeated here so each program stands alone.
#include <spdlog/spdlog.h>
#include <sys/stat.h>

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
#include "povstream/config/curve_keys.hpp"
#include "povstream/config/povray_config.hpp"
#include "povstream/server/security.hpp"
#include "povstream/server/server.hpp"

namespace pb = povstream::bench;

namespace {

constexpr std::array<int, 3> kDomain{128, 128, 64};

// A key pair that a parameter file can hold: Z85 text may contain "//" or "/*", which the parameter file
// refuses inside a quoted string (waLBerla would cut the line there), so such a pair is drawn again, as
// `povstream keygen` does. Both keys are checked: this benchmark writes the client's secret key inline too.
bool writable(const std::string& key) {
  return key.find("//") == std::string::npos && key.find("/*") == std::string::npos;
}
struct Keys {
  std::string pub, sec;
  Keys() {
    do std::tie(pub, sec) = povstream::server::new_key_pair();
    while (!writable(pub) || !writable(sec));
  }
};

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

std::string prm_for(const povstream::config::CellBox& b, const std::string& keys) {
  return "povray {\n  spacing 1;\n  queue drop;\n  queue_mb 1024;\n  close_timeout 20;\n" + keys +
         "  camera { position L <64,-200,32>; lookAt L <64,64,32>; }\n"
         "  DensField { x L 0.." +
         std::to_string(b.hi[0]) + "; y L 0.." + std::to_string(b.hi[1]) + "; z L 0.." +
         std::to_string(b.hi[2]) + "; field FIELD_DENS; range 0.9..1.1; precision 1; }\n}\n";
}

// Frames per batch: ~32 MiB of bulk, 64..4000 frames (four rows per iteration on a shared machine).
std::size_t frames_for(std::size_t n_bytes) {
  return std::clamp<std::size_t>((std::size_t(32) << 20) / n_bytes, 64, 4000);
}

// A server on loopback, CURVE with `server` keys allowing `allowed` when `server` is given.
povstream::server::ServeOptions serve_options(const std::string& out, const Keys* server,
                                              const std::vector<std::string>& allowed) {
  auto o = pb::counting_server(out);
  if (server) {
    o.curve.secret_key = server->sec;
    o.curve.public_key = server->pub;
    for (const auto& k : allowed) o.curve.allowed.push_back({k, ""});
  }
  return o;
}

std::vector<std::string> allowed_of(const Keys* client) {
  return client ? std::vector<std::string>{client->pub} : std::vector<std::string>{};
}

// The DEALER's CURVE keys (a client of `server_pub` with `client`'s), when `client` is given.
std::function<void(zmq::socket_t&)> curve_client(const Keys* client, const std::string& server_pub) {
  return [client, server_pub](zmq::socket_t& s) {
    if (!client) return;
    s.set(zmq::sockopt::curve_serverkey, server_pub);
    s.set(zmq::sockopt::curve_publickey, client->pub);
    s.set(zmq::sockopt::curve_secretkey, client->sec);
  };
}

// One hand-made client into one server.
struct WireRow {
  pb::ServerThread server;
  pb::Dealer push;
  std::uint64_t frame = 0;
  WireRow(const std::string& out, const Keys* server_keys, const Keys* client, const std::string& prm,
          const std::string& prm_text, std::uint64_t run_id, std::uint64_t digest)
      : server(serve_options(out, server_keys, allowed_of(client))),
        push(server.endpoint(), curve_client(client, server_keys ? server_keys->pub : "")) {
    push.send(pb::hello(run_id, 0, 1, digest));
    push.send(pb::config(run_id, prm, prm_text, kDomain, digest));
  }
};

struct AdaptorRow {
  pb::ServerThread server;
  std::unique_ptr<povstream::Adaptor> adaptor;
  std::uint64_t frame = 0, drops = 0;
  double busy = 0;  // seconds in the adaptor's calls, over the measured batches
  AdaptorRow(const std::string& out, const Keys* server_keys, const Keys* client, const std::string& prm)
      : server(serve_options(out, server_keys, allowed_of(client))) {
    povstream::AdaptorOptions ao;
    ao.parameter_file = prm;
    ao.domain = kDomain;
    ao.endpoint = server.endpoint();
    adaptor = povstream::Adaptor::open(ao, std::make_unique<povstream::adaptor::SerialComm>());
  }
};

void BM_Curve(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  const std::size_t m = frames_for(n);
  const auto box = patch_box(n);
  pb::TempDir dir("curve");
  const Keys server_keys, client_keys;
  const std::string key_file = dir.file(
      "client.key", povstream::config::key_file_text(client_keys.pub, client_keys.sec, "client.pub"));
  ::chmod(key_file.c_str(), 0600);  // as keygen writes it
  const std::string plain_text = prm_for(box, ""),
                    curve_text = prm_for(
                        box, "  server_key \"" + server_keys.pub + "\";\n  client_key " + key_file + ";\n");
  const std::string plain_prm = dir.file("plain.prm", plain_text),
                    curve_prm = dir.file("curve.prm", curve_text);
  std::vector<std::uint8_t> bulk(n);
  for (std::size_t i = 0; i < n; ++i) bulk[i] = static_cast<std::uint8_t>(i * 131);
  std::vector<double> field(static_cast<std::size_t>(kDomain[0]) * kDomain[1] * kDomain[2], 1.0);
  povstream_patch patch;
  const int lo[3] = {1, 1, 1}, hi[3] = {kDomain[0], kDomain[1], kDomain[2]};
  povstream_patch_contiguous(&patch, lo, hi, 0, field.data(), POVSTREAM_FLOAT64, 1, 1);

  const std::uint64_t run_id = 0x5eed0000beefull, digest = 7;
  WireRow wire_plain((dir.path / "wp").string(), nullptr, nullptr, plain_prm, plain_text, run_id, digest);
  WireRow wire_curve((dir.path / "wc").string(), &server_keys, &client_keys, curve_prm, curve_text, run_id,
                     digest);
  AdaptorRow ad_plain((dir.path / "ap").string(), nullptr, nullptr, plain_prm);
  AdaptorRow ad_curve((dir.path / "ac").string(), &server_keys, &client_keys, curve_prm);

  auto run_wire = [&](WireRow& r) {
    const auto t0 = pb::Clock::now();
    for (std::size_t f = 0; f < m; ++f) {
      r.push.send(pb::patch_header(run_id, r.frame + f, box), bulk.data(), n);
      r.push.send(pb::eof_header(run_id, r.frame + f, digest));
    }
    r.frame += m;
    const bool ok = r.server.wait([&](const auto& c) { return c.frames_written >= r.frame; }, 120);
    if (!ok) state.SkipWithError("a server did not complete its frames");
    return pb::seconds_since(t0);
  };
  auto run_adaptor = [&](AdaptorRow& r, bool measured) {
    const double busy0 = r.adaptor->stats().seconds;
    const auto t0 = pb::Clock::now();
    for (std::size_t f = 0; f < m; ++f) {
      r.adaptor->begin_frame(static_cast<std::int64_t>(r.frame + f));
      r.adaptor->put_field("FIELD_DENS", patch);
      r.drops += r.adaptor->end_frame() == povstream::FrameStatus::Dropped;
    }
    r.frame += m;
    const bool ok = r.server.wait([&](const auto& c) { return c.frames_written >= r.frame - r.drops; }, 120);
    const double t = pb::seconds_since(t0);
    if (!ok) state.SkipWithError("an adaptor's server did not complete its frames");
    if (measured) r.busy += r.adaptor->stats().seconds - busy0;
    return t;
  };
  run_wire(wire_plain), run_wire(wire_curve), run_adaptor(ad_plain, false), run_adaptor(ad_curve, false);

  double t[4] = {0, 0, 0, 0};
  std::uint64_t it = 0;
  pb::Order<4> order;
  for (auto _ : state) {
    double tc = 0;
    for (int row : order.next()) switch (row) {
        case 0:
          t[0] += run_wire(wire_plain);
          break;
        case 1:
          tc = run_wire(wire_curve);
          break;
        case 2:
          t[2] += run_adaptor(ad_plain, true);
          break;
        default:
          t[3] += run_adaptor(ad_curve, true);
          break;
      }
    t[1] += tc;
    ++it;
    state.SetIterationTime(tc);
  }
  ad_plain.adaptor->close();
  ad_curve.adaptor->close();
  const double frames = static_cast<double>(m * it), bytes = frames * static_cast<double>(n);
  state.counters["frames_per_batch"] = static_cast<double>(m);
  state.counters["plain_MBps"] = bytes / t[0] / 1e6;
  state.counters["curve_MBps"] = bytes / t[1] / 1e6;
  state.counters["plain_us_msg"] = 1e6 * t[0] / frames;  // per frame: one payload + one end-of-frame
  state.counters["curve_us_msg"] = 1e6 * t[1] / frames;
  state.counters["x_curve"] = t[1] / t[0];
  state.counters["ad_plain_MBps"] = bytes / t[2] / 1e6;
  state.counters["ad_curve_MBps"] = bytes / t[3] / 1e6;
  state.counters["x_ad_curve"] = t[3] / t[2];
  state.counters["ad_plain_us_frame"] = 1e6 * ad_plain.busy / frames;
  state.counters["ad_curve_us_frame"] = 1e6 * ad_curve.busy / frames;
  state.counters["drops"] = static_cast<double>(ad_plain.drops + ad_curve.drops);
  std::uint64_t lost = 0;
  for (const auto* s : {&wire_plain.server, &wire_curve.server, &ad_plain.server, &ad_curve.server}) {
    const auto c = s->counters();
    lost += c.rejected + c.frames_discarded + c.connections_refused;
  }
  state.counters["lost"] = static_cast<double>(lost);
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}

}  // namespace

BENCHMARK(BM_Curve)
    ->Name("Curve/bulk_bytes")
    ->Arg(4 << 10)
    ->Arg(64 << 10)
    ->Arg(1 << 20)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);
  pb::TableReporter reporter(
      "CURVE against plaintext: server ingest (write=false) and adaptor->server, tcp://127.0.0.1, same "
      "process",
      {{"frames_per_batch", "frames/batch", "%.0f"},
       {"plain_MBps", "plain MB/s", "%.0f"},
       {"curve_MBps", "CURVE MB/s", "%.0f"},
       {"plain_us_msg", "plain us/frame", "%.1f"},
       {"curve_us_msg", "CURVE us/frame", "%.1f"},
       {"x_curve", "CURVE / plain time", "%.2f"},
       {"ad_plain_MBps", "adaptor plain MB/s", "%.0f"},
       {"ad_curve_MBps", "adaptor CURVE MB/s", "%.0f"},
       {"x_ad_curve", "adaptor CURVE / plain time", "%.2f"},
       {"ad_plain_us_frame", "adaptor calls plain us/frame", "%.1f"},
       {"ad_curve_us_frame", "adaptor calls CURVE us/frame", "%.1f"},
       {"drops", "drops", "%.0f"},
       {"lost", "rejected+discarded+refused", "%.0f"}},
      std::vector<pb::Target>{});
  reporter.must_be_zero("drops");
  reporter.must_be_zero("lost");
  reporter.note(
      "Rates count bulk bytes (MB = 1e6 B); a frame is one payload of the size in the case name plus its "
      "end-of-frame. 'CURVE / plain time' is the time of a batch with CURVE over the same batch in plaintext "
      "(1 = free). The adaptor-calls columns are the solver's thread's time per frame (begin_frame, "
      "put_field, end_frame).");
  return pb::run_main(argc, argv, reporter);
}
