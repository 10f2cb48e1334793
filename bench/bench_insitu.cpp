// Table 5: what a frame costs the solver when it is streamed, against writing the same frame in situ as
// the waLBerla report's module does. The question a user of that module asks first.
//
// lbm-mini's real time loop (povstream::lbm, the `lbm` block of the parameter file, on every rank of
// MPI_COMM_WORLD) alternates two ways of writing a frame, each after its own time step and
// compute_macroscopic() (untimed), in an order shuffled every frame:
//   stream   lbm-mini's calls: begin_frame, put_field(FIELD_DENS), put_field(FIELD_VELOCITY), end_frame of
//            the public adaptor API, to a real `povstream serve` (started by bench/run-benchmarks.sh)
//   in situ  the report's module on the solver's thread: for every DensField each rank takes the values of
//            its block inside the DensField's box (the norm for FIELD_VELOCITY), quantizes them with the
//            project's quantizer, writes dat/<pid>/DensField<id>Patch0_<frame>.df3 and its include file
//            dat/<pid>/DensField<id>.inc with the scene library's writers, and fsyncs both files
// Before each timed operation the ranks meet in a barrier (untimed); a frame's time is the slowest rank's.
//
//   bench_insitu --endpoint tcp://127.0.0.1:PORT --out DIR [--prm FILE] [--frames N] [--reps R]
//                [--warmup STEPS] [--no-header]
//
// Prints one markdown table row per run (and the header unless --no-header), then the lines
// "streamed frames: N", which the script checks against the server's manifest, and "same fields: server
// frame S, in-situ frame F": a last frame written both ways from the same fields, whose df3 files the
// script compares (on one rank). Exit 0 ok, 1 a measurement
// is invalid (a frame was dropped) or a write failed, 2 usage or parameter-file error.
#include <fcntl.h>
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "lbm_block.hpp"  // solver-mini/app: the `lbm` block as lbm-mini reads it
#include "povstream/adaptor.hpp"
#include "povstream/config/parameter_file.hpp"
#include "povstream/config/povray_config.hpp"
#include "povstream/lbm/comm.hpp"
#include "povstream/lbm/solver.hpp"
#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/df3.hpp"
#include "povstream/scene/scene_writer.hpp"

#ifndef POVSTREAM_CANAL_PRM
#define POVSTREAM_CANAL_PRM "solver-mini/cases/canal.prm"
#endif

namespace cfg = povstream::config;
namespace lbm = povstream::lbm;
namespace scene = povstream::scene;
namespace pb = povstream::bench;

namespace {

struct Options {
  std::string prm = POVSTREAM_CANAL_PRM;
  std::string endpoint;
  std::string out;
  int frames = 100;
  int reps = 3;
  int warmup = 250;
  bool header = true;
};

const char* kUsage =
    "usage: bench_insitu --endpoint EP --out DIR [--prm FILE] [--frames N] [--reps R] [--warmup STEPS] "
    "[--no-header]\n";

bool parse(int argc, char** argv, Options& o, std::string& error) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) {
        error = a + " needs a value";
        return nullptr;
      }
      return argv[++i];
    };
    auto number = [&](int& dst, int min) {
      const char* v = value();
      if (!v) return false;
      char* end = nullptr;
      const long n = std::strtol(v, &end, 10);
      if (!*v || *end || n < min || n > 1000000) {
        error = a + ": not an integer in " + std::to_string(min) + "..1000000: " + v;
        return false;
      }
      dst = static_cast<int>(n);
      return true;
    };
    const char* v = nullptr;
    if (a == "--endpoint") {
      if (!(v = value())) return false;
      o.endpoint = v;
    } else if (a == "--out") {
      if (!(v = value())) return false;
      o.out = v;
    } else if (a == "--prm") {
      if (!(v = value())) return false;
      o.prm = v;
    } else if (a == "--frames") {
      if (!number(o.frames, 1)) return false;
    } else if (a == "--reps") {
      if (!number(o.reps, 1)) return false;
    } else if (a == "--warmup") {
      if (!number(o.warmup, 0)) return false;
    } else if (a == "--no-header") {
      o.header = false;
    } else {
      error = "unknown argument " + a;
      return false;
    }
  }
  if (o.endpoint.empty() || o.out.empty()) {
    error = "--endpoint and --out are required";
    return false;
  }
  return true;
}

// fsync of a file already written and closed (Linux flushes the inode's dirty pages whatever the fd).
void fsync_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(path + ": open for fsync: " + std::strerror(errno));
  const int r = ::fsync(fd);
  const int e = errno;
  ::close(fd);
  if (r != 0) throw std::runtime_error(path + ": fsync: " + std::strerror(e));
}

// One DensField as the report's module writes it on one rank: its block's part of the box is the rank's
// one patch (patch 0), quantized into a df3 per frame, described by the rank's include file.
struct InSituField {
  cfg::DensFieldSpec spec;
  cfg::CellBox local;  // spec.box within this rank's block (may be empty)
  scene::Quantizer quantizer;
  std::vector<double> values;
  std::vector<std::uint8_t> voxels;
  std::string include_text;
};

struct Phases {
  double quantize = 0, df3_write = 0, df3_fsync = 0, inc_write = 0, inc_fsync = 0;
};

class InSitu {
 public:
  InSitu(const cfg::PovrayConfig& config, const lbm::BlockGeometry& block, int pid, std::string dir)
      : block_(block), pid_(pid), dir_(std::move(dir)) {
    cfg::CellBox mine;
    mine.lo = block.lo;
    mine.hi = block.hi;
    for (const auto& df : config.densfields) {
      InSituField f{df,
                    df.box.intersect(mine),
                    scene::Quantizer(df.range_lo, df.range_hi, df.precision, df.interpolation),
                    {},
                    {},
                    {}};
      const auto cells = static_cast<std::size_t>(f.local.empty() ? 0 : f.local.cells());
      f.values.assign(cells, 0.0);
      f.voxels.assign(cells * static_cast<std::size_t>(df.precision), 0);
      f.include_text = scene::densfield_inc_patches(df, pid, {f.local});
      fields_.push_back(std::move(f));
    }
  }

  // Writes frame `frame` of every DensField from the solver's fields; returns the time of each phase.
  Phases write(const lbm::Solver& solver, std::uint64_t frame) {
    Phases p;
    std::vector<std::string> df3s, incs;
    for (auto& f : fields_) {
      auto t0 = pb::Clock::now();
      if (!f.local.empty()) {
        gather(f, solver);
        f.quantizer.run(f.values.data(), scene::ValueType::Float64, f.values.size(), f.voxels.data());
      }
      p.quantize += pb::seconds_since(t0);
      t0 = pb::Clock::now();
      if (!f.local.empty()) {
        df3s.push_back(dir_ + "/" + scene::df3_path_patch(f.spec.id, pid_, 0, frame));
        scene::write_df3(df3s.back(), f.local.size(), f.spec.precision, f.voxels.data());
      }
      p.df3_write += pb::seconds_since(t0);
      // Rewritten every frame (atomically, over the previous one), as a scene that may change between
      // frames needs it; write_text_atomic would skip an unchanged file.
      t0 = pb::Clock::now();
      // The report's per-process include, dat/<pid>/DensField<id>.inc.
      incs.push_back(dir_ + "/dat/" + std::to_string(pid_) + "/DensField" + std::to_string(f.spec.id) +
                     ".inc");
      scene::write_file_atomic(incs.back(), f.include_text.data(), f.include_text.size());
      p.inc_write += pb::seconds_since(t0);
    }
    auto t0 = pb::Clock::now();
    for (const auto& path : df3s) fsync_file(path);
    p.df3_fsync = pb::seconds_since(t0);
    t0 = pb::Clock::now();
    for (const auto& path : incs) fsync_file(path);
    p.inc_fsync = pb::seconds_since(t0);
    return p;
  }

  std::uint64_t df3_bytes() const {
    std::uint64_t n = 0;
    for (const auto& f : fields_)
      if (!f.local.empty()) n += 6 + f.voxels.size();
    return n;
  }

 private:
  // The values of the rank's part of the box, x fastest, from the solver's allocation (with ghosts).
  void gather(InSituField& f, const lbm::Solver& solver) const {
    const bool velocity = f.spec.field == "FIELD_VELOCITY";
    const double* src = velocity ? solver.velocity().data() : solver.density().data();
    const auto n = f.local.size();
    double* dst = f.values.data();
    for (int z = 0; z < n[2]; ++z)
      for (int y = 0; y < n[1]; ++y) {
        const std::ptrdiff_t row =
            block_.index(f.local.lo[0] - block_.lo[0] + 1, f.local.lo[1] - block_.lo[1] + 1 + y,
                         f.local.lo[2] - block_.lo[2] + 1 + z);
        if (velocity) {
          const double* u = src + 3 * row;
          for (int x = 0; x < n[0]; ++x)
            dst[x] =
                std::sqrt(u[3 * x] * u[3 * x] + u[3 * x + 1] * u[3 * x + 1] + u[3 * x + 2] * u[3 * x + 2]);
        } else {
          std::memcpy(dst, src + row, sizeof(double) * static_cast<std::size_t>(n[0]));
        }
        dst += n[0];
      }
  }

  lbm::BlockGeometry block_;
  int pid_;
  std::string dir_;
  std::vector<InSituField> fields_;
};

povstream_patch solver_patch(const lbm::BlockGeometry& b, const double* data, int components) {
  povstream_patch p{};
  for (int a = 0; a < 3; ++a) p.lo[a] = b.lo[a], p.hi[a] = b.hi[a];
  p.ghost = b.ghost;
  p.data = data;
  p.type = POVSTREAM_FLOAT64;
  p.components = components;
  p.stride_x = components * b.stride[0];
  p.stride_y = components * b.stride[1];
  p.stride_z = components * b.stride[2];
  p.stride_c = 1;
  return p;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Per frame, each the slowest rank's: the two ways of writing it, the in-situ work without the include
// files (as if they were written once per run), the in-situ phases, and the time step.
enum Metric {
  kStream,
  kInSitu,
  kDf3Only,
  kQuantize,
  kDf3Write,
  kDf3Fsync,
  kIncWrite,
  kIncFsync,
  kStep,
  kMetrics
};
using Rep = std::array<double, kMetrics>;  // seconds per frame (kStep: per step)

int run(int argc, char** argv) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  auto complain = [&](const std::string& s) {
    if (rank == 0) std::fprintf(stderr, "bench_insitu: %s\n", s.c_str());
  };
  Options o;
  std::string error;
  if (!parse(argc, argv, o, error)) {
    complain(error);
    if (rank == 0) std::fputs(kUsage, stderr);
    return 2;
  }

  lbm_mini::RunSettings settings;
  cfg::PovrayConfig config;
  try {
    const auto file = cfg::ParameterFile::load(o.prm);
    const auto* block = file.root().find_block("lbm");
    if (!block) throw cfg::ConfigError({o.prm, 1, 1}, "no `lbm { ... }` block");
    settings = lbm_mini::read_lbm_block(*block);
    cfg::Domain domain;
    domain.cells = settings.params.domain;
    config = cfg::load_povray(file, domain);
  } catch (const cfg::ConfigError& e) {
    complain(e.what());
    return 2;
  }
  if (config.densfields.empty()) {
    complain(o.prm + ": the povray block has no DensField: nothing to write");
    return 2;
  }

  lbm::Comm comm(MPI_COMM_WORLD, settings.params.domain, settings.params.periodic);
  lbm::Solver solver(settings.params, comm);
  for (int i = 0; i < o.warmup; ++i) solver.step();
  solver.compute_macroscopic();
  const auto& blk = comm.block();

  povstream::AdaptorOptions ao;
  ao.parameter_file = o.prm;
  ao.domain = settings.params.domain;
  ao.endpoint = o.endpoint;
  std::unique_ptr<povstream::Adaptor> adaptor;
  try {
    adaptor = povstream::Adaptor::open(ao, povstream::adaptor::make_mpi_comm(MPI_COMM_WORLD));
  } catch (const std::exception& e) {
    complain(e.what());
    return 2;
  }
  const bool need_rho = adaptor->needs_field("FIELD_DENS"), need_u = adaptor->needs_field("FIELD_VELOCITY");
  const auto rho = solver_patch(blk, solver.density().data(), 1);
  const auto u = solver_patch(blk, solver.velocity().data(), 3);

  std::filesystem::create_directories(o.out);
  InSitu insitu(config, blk, rank, o.out);
  const std::int64_t spacing = config.spacing;
  std::int64_t stream_step = 0;
  std::uint64_t insitu_frame = 0, streamed = 0, last_streamed = 0;

  // One time step (max over ranks), then the fields as lbm-mini computes them for a written step.
  auto step = [&] {
    const auto t0 = pb::Clock::now();
    solver.step();
    const double t = pb::seconds_since(t0);
    solver.compute_macroscopic();
    return t;
  };
  auto stream = [&] {
    const auto t0 = pb::Clock::now();
    if (!adaptor->begin_frame(stream_step += spacing))
      throw std::runtime_error("begin_frame did not take a step that is a multiple of `spacing`");
    if (need_rho) adaptor->put_field("FIELD_DENS", rho);
    if (need_u) adaptor->put_field("FIELD_VELOCITY", u);
    povstream::FrameStats fs{};
    adaptor->end_frame(&fs);
    last_streamed = fs.frame;
    ++streamed;
    return pb::seconds_since(t0);
  };

  std::vector<Rep> reps;
  pb::Order<2> order;  // same seed on every rank: the same order everywhere
  // Warm-up frames of both kinds (first touches, connection, first files), not timed.
  for (int i = 0; i < 3; ++i) step(), stream(), step(), insitu.write(solver, insitu_frame++);
  for (int r = 0; r < o.reps; ++r) {
    Rep rep{};
    for (int f = 0; f < o.frames; ++f) {
      Rep t{};  // this rank's times, then the slowest rank's
      for (int op : order.next()) {
        t[kStep] += step();
        MPI_Barrier(MPI_COMM_WORLD);
        if (op == 0) {
          t[kStream] = stream();
        } else {
          const auto t0 = pb::Clock::now();
          const Phases p = insitu.write(solver, insitu_frame++);
          t[kInSitu] = pb::seconds_since(t0);
          t[kDf3Only] = p.quantize + p.df3_write + p.df3_fsync;
          t[kQuantize] = p.quantize, t[kDf3Write] = p.df3_write, t[kDf3Fsync] = p.df3_fsync;
          t[kIncWrite] = p.inc_write, t[kIncFsync] = p.inc_fsync;
        }
      }
      Rep slowest{};
      MPI_Allreduce(t.data(), slowest.data(), kMetrics, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
      for (int m = 0; m < kMetrics; ++m) rep[m] += slowest[m];
    }
    for (int m = 0; m < kMetrics; ++m) rep[m] /= o.frames;
    rep[kStep] /= 2;  // two steps per frame
    reps.push_back(rep);
  }
  // One more frame of each kind from the same fields (no step between them), untimed: the script
  // compares the in-situ df3 files with the server's (on one rank, one patch is the whole box).
  stream();
  insitu.write(solver, insitu_frame++);
  adaptor->close();
  const auto st = adaptor->stats();
  std::uint64_t local[2] = {st.frames_dropped, insitu.df3_bytes()}, total[2] = {0, 0};
  MPI_Reduce(local, total, 2, MPI_UINT64_T, MPI_SUM, 0, MPI_COMM_WORLD);
  std::uint64_t shipped = st.bytes_sent / std::max<std::uint64_t>(st.frames_sent, 1), shipped_total = 0;
  MPI_Reduce(&shipped, &shipped_total, 1, MPI_UINT64_T, MPI_SUM, 0, MPI_COMM_WORLD);

  if (rank == 0) {
    auto med = [&](Metric m) {
      std::vector<double> v;
      for (const auto& r : reps) v.push_back(r[m]);
      return 1e3 * median(v);
    };
    std::vector<double> ratio, df3_ratio;
    for (const auto& r : reps)
      ratio.push_back(r[kInSitu] / r[kStream]), df3_ratio.push_back(r[kDf3Only] / r[kStream]);
    const double m = median(ratio);
    if (o.header) {
      std::printf(
          "\n### Streaming a frame vs writing it in situ as the report's module does, inside lbm-mini's "
          "time loop (%s, %dx%dx%d)\n\n",
          std::filesystem::path(o.prm).filename().c_str(), settings.params.domain[0],
          settings.params.domain[1], settings.params.domain[2]);
      std::printf(
          "| ranks | frames | in situ ms | gather+quantize ms | df3 write ms | df3 fsync ms | inc write ms | "
          "inc fsync ms | df3 KiB | stream ms | shipped KiB | LBM step ms | drops | df3 only / stream | "
          "in situ / stream (min..max) | target >= 20 |\n"
          "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    }
    std::printf(
        "| %d (%dx%dx%d) | %d x %d | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.0f | %.3f | %.0f | %.2f | "
        "%llu | "
        "%.1f | **%.1f** (%.1f..%.1f) | %s |\n",
        size, comm.dims()[0], comm.dims()[1], comm.dims()[2], o.reps, o.frames, med(kInSitu), med(kQuantize),
        med(kDf3Write), med(kDf3Fsync), med(kIncWrite), med(kIncFsync), total[1] / 1024.0, med(kStream),
        shipped_total / 1024.0, med(kStep), static_cast<unsigned long long>(total[0]), median(df3_ratio), m,
        *std::min_element(ratio.begin(), ratio.end()), *std::max_element(ratio.begin(), ratio.end()),
        total[0] ? "**invalid: drops**" : (m >= 20 ? "met" : "**missed**"));
    std::printf("streamed frames: %llu\n", static_cast<unsigned long long>(streamed));
    std::printf("same fields: server frame %llu, in-situ frame %llu\n",
                static_cast<unsigned long long>(last_streamed),
                static_cast<unsigned long long>(insitu_frame - 1));
    std::fflush(stdout);
  }
  return total[0] && rank == 0 ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int code = 0;
  try {
    code = run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_insitu: %s\n", e.what());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  MPI_Finalize();
  return code;
}
