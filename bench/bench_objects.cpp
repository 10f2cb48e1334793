// Rigid objects (issue 10): what they cost on the solver's side and in the server's Objects stage.
//   Objects/adaptor/<N>  one frame of N objects through the real adaptor (begin_frame + put_objects +
//                        end_frame, validation and the copy of 176 bytes per object included) to a drain in
//                        another process, paired with a memcpy of the same bytes.
//   Objects/stage/<N>    the server's Objects stage for one frame of N objects (decode, key by id, the
//                        ordered step with history and the include's text, and the include written to disk).
//   Objects/stage_track/<N>  the same with `track`: the average over the run's first 50 frames (tracks of 1
//                        to 50 positions per object).
// The objects: spheres scattered through a 256^3 domain, each with a force (vis type with `force`).
//
//   bench_objects --write-scene DIR N [FRAMES]   writes a scene of N objects (FRAMES frames, tracks on if
//                                                FRAMES > 1) for bench_objects_parse.sh, and exits.
#include <time.h>

#include <cstring>
#include <vector>

#include "adaptor_bench.hpp"
#include "bench_common.hpp"
#include "povstream/server/frame_writer.hpp"
#include "povstream/server/stages/objects_stage.hpp"
#include "povstream/wire/object_record.hpp"

namespace pb = povstream::bench;
using pb::drain;
namespace rec = povstream::wire::object_record;

namespace {

constexpr int kN = 256;  // domain edge (cells)

// CPU time of the calling thread: on a loaded machine the wall time also holds the waits for a core.
double thread_cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

pb::TempDir& scratch() {
  static pb::TempDir d("objects");
  return d;
}

const char* kPrm = R"(
povray {
  spacing 1;
  queue drop;
  queue_mb 512;
  close_timeout 10;
  camera { position L <128,128,600>; lookAt L <128,128,128>; sky <0,1,0>; pointlight { position L <128,128,600>; } }
  PovVisType { id 1; texture pigment{ rgb <0.2,0.4,1> }; force; }
  PovVisType { id 2; texture pigment{ rgb <0.2,0.4,1> }; force; track; }
}
)";

std::vector<povstream_object> scattered(std::size_t n, int vis_type, int frame) {
  pb::Rng rng(42);
  std::vector<povstream_object> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    povstream_object& o = v[i];
    o = povstream_object{};
    o.id = i + 1;
    o.shape = POVSTREAM_SPHERE;
    o.vis_type = vis_type;
    o.size[0] = 0.5;
    for (int a = 0; a < 3; ++a) {
      o.position[a] = rng.uniform(2, kN - 2);
      o.velocity[a] = rng.uniform(-1, 1);
      o.force[a] = rng.uniform(-1, 1);
    }
    o.position[0] += 0.5 * frame;  // moving: the tracks have distinct points
    const double h = rng.uniform(0, 3);
    o.rotation[0] = std::cos(h), o.rotation[3] = std::sin(h);
  }
  return v;
}

// The records the adaptor would send for them (they are valid: no check fails).
std::vector<double> records(const std::vector<povstream_object>& objs) {
  std::vector<double> r(objs.size() * rec::kDoubles);
  for (std::size_t i = 0; i < objs.size(); ++i) {
    const auto& o = objs[i];
    double* d = r.data() + i * rec::kDoubles;
    rec::put_id(d, o.id), d[rec::kShape] = o.shape, d[rec::kVisType] = o.vis_type;
    for (int a = 0; a < 3; ++a) {
      d[rec::kSize + a] = a == 0 ? o.size[0] : 0;
      d[rec::kPosition + a] = o.position[a];
      d[rec::kVelocity + a] = o.velocity[a];
      d[rec::kAngularVelocity + a] = o.angular_velocity[a];
      d[rec::kForce + a] = o.force[a];
    }
    for (int a = 0; a < 4; ++a) d[rec::kRotation + a] = o.rotation[a];
  }
  return r;
}

std::shared_ptr<const povstream::server::RunConfig> run_config() {
  return povstream::server::make_run_config(1, 1, "objects.prm", kPrm, {kN, kN, kN}, 1.0, {});
}

povstream::server::CompleteFrame frame_of(const std::vector<double>& r, std::uint64_t frame) {
  povstream::server::CompleteFrame f;
  f.frame = frame;
  povstream::server::Payload p;
  p.kind = povstream::server::PayloadKind::Objects;
  p.type = povstream::server::ValueType::Float64;
  p.components = int(rec::kDoubles);
  p.gridded = false;
  p.records = r.size() / rec::kDoubles;
  p.bulk = std::make_shared<zmq::message_t>(r.data(), r.size() * sizeof(double));
  f.payloads[p.kind].push_back(std::move(p));
  return f;
}

void BM_Adaptor(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  const auto objs = scattered(n, 1, 0);
  auto a = pb::open_adaptor(scratch().file("objects.prm", kPrm), kN);
  const std::size_t bytes = n * rec::kDoubles * sizeof(double);
  std::vector<std::uint8_t> dst(bytes, 1);
  std::uint64_t step = 0, frames = 0, drops = 0, shipped = 0;
  double t_adaptor = 0, t_memcpy = 0, t_cpu = 0;
  pb::Order<2> order;
  for (auto _ : state) {
    double ta = 0;
    for (int op : order.next()) {
      if (op == 0) {
        const auto before = a->stats().bytes_sent;
        const double c0 = thread_cpu_seconds();
        const auto t0 = pb::Clock::now();
        a->begin_frame(static_cast<std::int64_t>(step++));
        a->put_objects(objs.data(), objs.size());
        drops += a->end_frame() == povstream::FrameStatus::Dropped;
        ta = pb::seconds_since(t0);
        t_cpu += thread_cpu_seconds() - c0;
        shipped += a->stats().bytes_sent - before;
        // Untimed: the next frame starts with an empty queue.
        while (drain().bulk_bytes() < shipped || a->stats().bytes_in_flight > 0)
          std::this_thread::sleep_for(std::chrono::microseconds(20));
      } else {
        const auto t0 = pb::Clock::now();
        std::memcpy(dst.data(), objs.data(), objs.size() * sizeof(povstream_object));
        benchmark::ClobberMemory();
        t_memcpy += pb::seconds_since(t0);
      }
    }
    ++frames;
    t_adaptor += ta;
    state.SetIterationTime(ta);
  }
  a->close();
  const double f = static_cast<double>(frames);
  state.counters["objects"] = double(n);
  state.counters["adaptor_us"] = 1e6 * t_adaptor / f;
  state.counters["per_object_ns"] = 1e9 * t_adaptor / f / double(n);
  state.counters["cpu_per_object_ns"] = 1e9 * t_cpu / f / double(n);
  state.counters["memcpy_us"] = 1e6 * t_memcpy / f;
  state.counters["x_memcpy"] = t_adaptor / t_memcpy;
  state.counters["KiB"] = bytes / 1024.0;
  state.counters["drops"] = double(drops);
}

void BM_Stage(benchmark::State& state, bool track) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  pb::TempDir out("objects-stage");
  const auto run = run_config();
  std::vector<std::unique_ptr<povstream::server::Stage>> stages;
  stages.push_back(std::make_unique<povstream::server::stages::ObjectsStage>());
  povstream::server::FrameWriter writer(out.path.string(), std::move(stages));
  writer.write_scene(*run);
  std::uint64_t frame = 0;
  double t = 0, cpu = 0, bytes = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const auto r = records(scattered(n, track ? 2 : 1, int(frame)));
    const auto cf = frame_of(r, frame);
    state.ResumeTiming();
    const double c0 = thread_cpu_seconds();
    const auto t0 = pb::Clock::now();
    auto w = writer.write(*run, cf);
    writer.commit(*run, w);
    t += pb::seconds_since(t0);
    cpu += thread_cpu_seconds() - c0;
    for (const auto& s : w.scene_files) bytes += double(s.text.size());
    ++frame;
  }
  state.counters["objects"] = double(n);
  state.counters["stage_ms"] = 1e3 * t / double(frame);
  state.counters["per_object_ns"] = 1e9 * t / double(frame) / double(n);
  state.counters["cpu_ms"] = 1e3 * cpu / double(frame);
  state.counters["include_MB"] = bytes / double(frame) / 1e6;
}

int write_scene(const std::string& dir, std::size_t n, int frames) {
  const auto run = run_config();
  povstream::server::FrameWriter writer(dir);
  for (int f = 0; f < frames; ++f) {
    const auto cf = frame_of(records(scattered(n, frames > 1 ? 2 : 1, f)), std::uint64_t(f));
    auto w = writer.write(*run, cf);
    writer.commit(*run, w);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 4 && std::string(argv[1]) == "--write-scene")
    return write_scene(argv[2], std::stoul(argv[3]), argc >= 5 ? std::stoi(argv[4]) : 1);
  drain().start();  // before any thread exists
  for (int n : {1, 1000, 100000}) {
    benchmark::RegisterBenchmark("Objects/adaptor", BM_Adaptor)
        ->Arg(n)
        ->UseManualTime()
        ->Unit(benchmark::kMicrosecond)
        ->Iterations(n >= 100000 ? 50 : 1000);
    benchmark::RegisterBenchmark("Objects/stage", BM_Stage, false)
        ->Arg(n)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(n >= 100000 ? 5 : 200);
  }
  for (int n : {1, 1000})
    benchmark::RegisterBenchmark("Objects/stage_track", BM_Stage, true)
        ->Arg(n)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(50);
  pb::TableReporter reporter(std::vector<pb::Table>{
      {"Objects/adaptor",
       "Adaptor: one frame of N objects (begin_frame + put_objects + end_frame) vs memcpy of the records",
       {{"objects", "objects", "%.0f"},
        {"KiB", "KiB shipped", "%.1f"},
        {"adaptor_us", "adaptor us", "%.1f"},
        {"per_object_ns", "ns per object", "%.1f"},
        {"cpu_per_object_ns", "CPU ns per object", "%.1f"},
        {"memcpy_us", "memcpy us", "%.2f"},
        {"x_memcpy", "adaptor / memcpy", "%.1f"},
        {"drops", "drops", "%.0f"}},
       {}},
      {"Objects/stage/",
       "Server: the Objects stage, one frame of N objects (force drawn, no track)",
       {{"objects", "objects", "%.0f"},
        {"stage_ms", "stage ms per frame", "%.3f"},
        {"cpu_ms", "CPU ms per frame", "%.3f"},
        {"per_object_ns", "ns per object", "%.0f"},
        {"include_MB", "include MB", "%.2f"}},
       {}},
      {"Objects/stage_track",
       "Server: the Objects stage with tracks, mean over the first 50 frames",
       {{"objects", "objects", "%.0f"},
        {"stage_ms", "stage ms per frame", "%.3f"},
        {"cpu_ms", "CPU ms per frame", "%.3f"},
        {"per_object_ns", "ns per object", "%.0f"},
        {"include_MB", "include MB", "%.2f"}},
       {}}});
  reporter.must_be_zero("drops");
  return pb::run_main(argc, argv, reporter);
}
