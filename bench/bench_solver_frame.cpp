// Table 1b: what the adaptor costs a solver rank per frame *inside a solver's time loop*, against a plain
// memcpy of the bytes it ships, made at the same point of the same loop.
//
// bench_adaptor (table 1) times frames back to back, so the solver's block and the memcpy's destination
// stay in this CPU's cache between operations: the worst case for the adaptor, whose streaming stores
// bypass the cache. In a real run every frame follows at least one time step, and a D3Q19 step of a 64^3
// block streams ~80 MB of populations through the caches. Here every timed operation follows one real step
// of lbm-mini's solver (povstream::lbm, 64^3 cells, one rank, the canal's boundaries and obstacle) and its
// compute_macroscopic(), exactly as lbm-mini calls the adaptor; the fields handed over are the solver's own
// (double; velocity with three interleaved components, shipped as the norm).
// Operations, in an order shuffled every iteration, each after its own step:
//   frame    begin_frame + put_field + end_frame of the real adaptor, streaming to a ROUTER socket in a
//            child process over tcp://127.0.0.1 that acknowledges as the server does (the frame's network
//            transfer overlaps the next step, as in a run)
//   memcpy   memcpy of exactly the shipped bytes into a preallocated buffer (the target's baseline)
//   read     memcpy of the bytes the adaptor reads (3x the shipped bytes for the velocity norm)
//   extract  the adaptor's own extraction (adaptor/src/extract.cpp, streaming stores) into a preallocated
//            buffer that is never sent: frame - extract is what protocol, pool and queue add
//   written  the memcpy, then its destination written back to memory (clwb) inside the timed window: the
//            memcpy leaves its dirty lines for the next step to write back, where they are lost in the
//            step's spread, while the adaptor's streaming stores have written every byte by the frame's end
//   none     nothing: the step after it is the step as it is without any frame
// The step itself is timed too: the frame's share of a step is what a user pays when every step is written.
// And the step is timed by what came before it: an operation's cost to the solver is its own time plus
// what it adds to the next step (the median over iterations of the step after it less the step after none
// in the same iteration). That counts
// what a memcpy defers: its destination's dirty lines, written back while the next step streams its
// populations.
// Besides the means, the medians over a repetition's operations (`*_med_us`, `x_memcpy_med`) and the 90th
// percentiles and maxima: an operation descheduled by other work on the machine moves a mean by its whole
// delay, a median hardly at all.
// BENCH_FRAMES=N (environment) sets the frames per repetition (default 100), e.g. for a profile.
#include <mpi.h>
#if defined(__x86_64__) && defined(__GNUC__)
#include <cpuid.h>
#include <immintrin.h>
#endif

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "adaptor_bench.hpp"
#include "bench_common.hpp"
#include "extract.hpp"  // adaptor/src
#include "povstream/adaptor.hpp"
#include "povstream/lbm/comm.hpp"
#include "povstream/lbm/solver.hpp"

namespace pb = povstream::bench;
namespace lbm = povstream::lbm;
using pb::drain;

namespace {

constexpr int kN = 64;

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
// The q-quantile (0..1) of v, nearest rank.
double quantile_of(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("clwb"))) void write_back_clwb(const std::uint8_t* p, std::size_t n) {
  for (std::size_t o = 0; o < n; o += 64) _mm_clwb(const_cast<std::uint8_t*>(p + o));
  _mm_sfence();
}
void write_back_clflush(const std::uint8_t* p, std::size_t n) {
  for (std::size_t o = 0; o < n; o += 64) _mm_clflush(p + o);
  _mm_mfence();
}
// Writes the lines of [p, p + n) back to memory: clwb where the CPU has it (it keeps the lines), else
// clflush (which also evicts them).
void write_back(const std::uint8_t* p, std::size_t n) {
  static const bool has_clwb = [] {
    unsigned a = 0, b = 0, c = 0, d = 0;
    return __get_cpuid_count(7, 0, &a, &b, &c, &d) && (b & (1u << 24));
  }();
  has_clwb ? write_back_clwb(p, n) : write_back_clflush(p, n);
}
#else
void write_back(const std::uint8_t*, std::size_t) {}  // no portable equivalent: the column reads as memcpy
#endif

pb::TempDir& scratch() {
  static pb::TempDir d("solver-frame");
  return d;
}

// The canal of solver-mini/cases/canal.prm scaled to 64^3: inflow u_y = 0.01 at ymin, outflow at ymax,
// no-slip walls elsewhere, a central cube obstacle.
lbm::Params canal() {
  lbm::Params p;
  p.domain = {kN, kN, kN};
  p.collision = lbm::Collision::TRT;
  p.tau = 1.0;
  p.faces[lbm::YMin].kind = lbm::FaceCondition::Kind::Velocity;
  p.faces[lbm::YMin].velocity = {0, 0.01, 0};
  p.faces[lbm::YMax].kind = lbm::FaceCondition::Kind::Outflow;
  lbm::CellBox3 box;
  box.lo = {26, 26, 26};
  box.hi = {38, 38, 38};
  p.obstacles.push_back(box);
  return p;
}

struct Case {
  const char* field;  // FIELD_DENS or FIELD_VELOCITY
  const char* z;      // the DensField's z range: the whole block, or Listing 4's slice
};

void BM_SolverFrame(benchmark::State& state, Case c) {
  lbm::Comm comm(MPI_COMM_WORLD, {kN, kN, kN}, {false, false, false});
  lbm::Solver solver(canal(), comm);
  for (int i = 0; i < 50; ++i) solver.step();  // past the first steps' start-up transient
  solver.compute_macroscopic();

  const bool vel = std::string(c.field) == "FIELD_VELOCITY";
  auto a = pb::open_adaptor(
      scratch().file("solver-frame.prm", pb::densfield_prm(c.field, c.z, vel ? "0..0.02" : "0.99..1.01")),
      kN);
  const bool slice = std::string(c.z).find("..'domainZ'") == std::string::npos;
  const auto& g = solver.block();
  const int lo[3] = {g.lo[0], g.lo[1], g.lo[2]}, hi[3] = {g.hi[0], g.hi[1], g.hi[2]};
  const double* field = vel ? solver.velocity().data() : solver.density().data();
  povstream_patch patch;
  povstream_patch_contiguous(&patch, lo, hi, g.ghost, field, POVSTREAM_FLOAT64, vel ? 3 : 1, 1);

  const std::size_t cells = static_cast<std::size_t>(kN) * kN * (slice ? 1 : kN);
  const std::size_t shipped = cells * sizeof(double);
  const std::size_t read = shipped * (vel ? 3 : 1);
  std::vector<std::uint8_t> dst(read, 1);  // preallocated and touched
  const auto* src = reinterpret_cast<const std::uint8_t*>(field);
  const std::uint64_t shipped_before = drain().bulk_bytes();
  std::uint64_t shipped_total = 0;

  // One time step (timed), then the macroscopic fields as lbm-mini computes them before it writes a frame
  // (untimed: lbm-mini does it only on written steps).
  auto step = [&] {
    const auto t0 = pb::Clock::now();
    solver.step();
    const double t = pb::seconds_since(t0);
    solver.compute_macroscopic();
    return t;
  };
  povstream::config::CellBox box;
  box.lo = {1, 1, slice ? kN / 2 : 1}, box.hi = {kN, kN, slice ? kN / 2 : kN};
  // Aligned to a cache line, as the adaptor's send buffers are: a vector's heap block would start 16 bytes
  // into a line, and every row's first and last partial line would then be stored through the cache and
  // written back after the timed window, which makes the copy look cheaper than the adaptor's.
  const std::unique_ptr<double, decltype(&std::free)> own_block(
      static_cast<double*>(std::aligned_alloc(64, (cells * sizeof(double) + 63) / 64 * 64)), &std::free);
  std::memset(own_block.get(), 0, cells * sizeof(double));
  struct {
    double* p;
    double* data() const { return p; }
  } own{own_block.get()};
  auto extract = [&] {
    const auto t0 = pb::Clock::now();
    povstream::adaptor::extract(patch, box, own.data());
    benchmark::ClobberMemory();
    return pb::seconds_since(t0);
  };
  double t_frame = 0, t_memcpy = 0, t_read = 0, t_extract = 0, t_step = 0;
  // Per operation too, for medians: a descheduled operation moves a mean, hardly a median.
  std::vector<double> each_frame, each_memcpy, each_extract, each_written;
  enum Op { kFrame, kMemcpy, kRead, kWritten, kExtract, kNone, kOps };
  std::array<std::vector<double>, kOps> step_after;  // the step times after each operation
  std::uint64_t drops = 0, frames = 0, steps = 0;
  auto frame = [&] {
    const auto f = pb::timed_frame(*a, solver.time_step(), c.field, patch);
    drops += f.dropped;
    if (!f.dropped && f.sent != shipped)
      state.SkipWithError(
          ("shipped " + std::to_string(f.sent) + " bytes, expected " + std::to_string(shipped)).c_str());
    shipped_total += f.sent;
    return f.seconds;
  };
  auto copy = [&](std::size_t bytes) {
    const auto t0 = pb::Clock::now();
    std::memcpy(dst.data(), src, bytes);
    benchmark::ClobberMemory();
    return pb::seconds_since(t0);
  };
  auto copy_written = [&] {
    const auto t0 = pb::Clock::now();
    std::memcpy(dst.data(), src, shipped);
    write_back(dst.data(), shipped);
    return pb::seconds_since(t0);
  };
  for (int i = 0; i < 3; ++i) step(), frame(), copy(read);  // warm-up: first touches

  pb::Order<kOps> order;
  int last = -1;  // the first step follows the warm-up, no timed operation
  for (auto _ : state) {
    double tf = 0;
    for (int op : order.next()) {
      const double ts = step();
      t_step += ts;
      ++steps;
      if (last >= 0) step_after[std::size_t(last)].push_back(ts);
      last = op;
      switch (op) {
        case kFrame:
          tf = frame();
          each_frame.push_back(tf);
          break;
        case kMemcpy:
          each_memcpy.push_back(copy(shipped));
          t_memcpy += each_memcpy.back();
          break;
        case kRead:
          t_read += copy(read);
          break;
        case kWritten:
          each_written.push_back(copy_written());
          break;
        case kExtract:
          each_extract.push_back(extract());
          t_extract += each_extract.back();
          break;
        default:
          break;
      }
    }
    ++frames;
    t_frame += tf;
    state.SetIterationTime(tf);
  }
  // Every shipped byte must have reached the drain (the frames were really sent, not just queued).
  a->close();
  const auto deadline = pb::Clock::now() + std::chrono::seconds(10);
  while (drain().bulk_bytes() - shipped_before < shipped_total && pb::Clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (drain().bulk_bytes() - shipped_before < shipped_total)
    state.SkipWithError("the drain did not receive every shipped byte");

  const double n = static_cast<double>(frames);
  state.counters["shipped_KiB"] = shipped / 1024.0;
  state.counters["read_KiB"] = read / 1024.0;
  state.counters["adaptor_us"] = 1e6 * t_frame / n;
  state.counters["memcpy_us"] = 1e6 * t_memcpy / n;
  state.counters["memcpy_read_us"] = 1e6 * t_read / n;
  state.counters["extract_us"] = 1e6 * t_extract / n;
  state.counters["step_ms"] = 1e3 * t_step / static_cast<double>(steps);
  state.counters["step_share"] = 100.0 * t_frame / n / (t_step / static_cast<double>(steps));
  state.counters["x_memcpy"] = t_frame / t_memcpy;
  state.counters["x_memcpy_read"] = t_frame / t_read;
  const double med_frame = median_of(each_frame), med_memcpy = median_of(each_memcpy);
  state.counters["adaptor_med_us"] = 1e6 * med_frame;
  state.counters["memcpy_med_us"] = 1e6 * med_memcpy;
  state.counters["extract_med_us"] = 1e6 * median_of(each_extract);
  state.counters["x_memcpy_med"] = med_frame / med_memcpy;
  state.counters["written_med_us"] = 1e6 * median_of(each_written);
  state.counters["x_written_med"] = med_frame / median_of(each_written);
  // The cost to the solver: the operation plus what it adds to the step after it. What it adds is the
  // median over iterations of (the step after it - the step after no operation in the same iteration):
  // pairs taken a few steps apart cancel the slow drifts of the step's time that a difference of two
  // medians over the whole run keeps.
  const double step_alone = median_of(step_after[kNone]);
  auto added = [&](Op op) {
    std::vector<double> d;
    const auto& a = step_after[op];
    const auto& none = step_after[kNone];
    for (std::size_t i = 0; i < std::min(a.size(), none.size()); ++i) d.push_back(a[i] - none[i]);
    return median_of(d);
  };
  const double after_frame = added(kFrame), after_memcpy = added(kMemcpy);
  const double solver_frame = med_frame + after_frame;
  const double solver_memcpy = med_memcpy + after_memcpy;
  state.counters["step_alone_ms"] = 1e3 * step_alone;
  state.counters["after_frame_us"] = 1e6 * after_frame;
  state.counters["after_memcpy_us"] = 1e6 * after_memcpy;
  state.counters["solver_frame_us"] = 1e6 * solver_frame;
  state.counters["solver_memcpy_us"] = 1e6 * solver_memcpy;
  state.counters["x_solver"] = solver_frame / solver_memcpy;
  state.counters["adaptor_p90_us"] = 1e6 * quantile_of(each_frame, 0.9);
  state.counters["memcpy_p90_us"] = 1e6 * quantile_of(each_memcpy, 0.9);
  state.counters["adaptor_max_us"] = 1e6 * quantile_of(each_frame, 1.0);
  state.counters["memcpy_max_us"] = 1e6 * quantile_of(each_memcpy, 1.0);
  state.counters["drops"] = static_cast<double>(drops);
  state.SetBytesProcessed(static_cast<std::int64_t>(shipped * frames));
}

void register_all() {
  struct Named {
    const char* name;
    Case c;
  };
  const Named cases[] = {
      {"dens_whole", {"FIELD_DENS", "0..'domainZ'"}},
      {"vel_whole", {"FIELD_VELOCITY", "0..'domainZ'"}},
      {"vel_slice", {"FIELD_VELOCITY", "32..32"}},  // Listing 4: the plane z = const
  };
  for (const auto& n : cases)
    benchmark::RegisterBenchmark((std::string("SolverFrame/f64/") + n.name).c_str(), BM_SolverFrame, n.c)
        ->UseManualTime()
        ->Unit(benchmark::kMicrosecond)
        ->Iterations(std::getenv("BENCH_FRAMES") ? std::atoi(std::getenv("BENCH_FRAMES"))
                                                 : 100);  // every iteration runs 6 solver steps
}

}  // namespace

int main(int argc, char** argv) {
  drain().start();  // before MPI or any other thread exists
  MPI_Init(&argc, &argv);
  register_all();
  pb::TableReporter reporter(
      "Adaptor time per frame inside lbm-mini's time loop (64^3 block, each operation after one step) vs "
      "memcpy of the shipped bytes",
      {{"shipped_KiB", "shipped KiB", "%.0f"},
       {"read_KiB", "read KiB", "%.0f"},
       {"adaptor_us", "adaptor us", "%.1f"},
       {"memcpy_us", "memcpy us", "%.1f"},
       {"memcpy_read_us", "memcpy of read KiB us", "%.1f"},
       {"extract_us", "adaptor's extraction, unsent buffer us", "%.1f"},
       {"x_memcpy_read", "adaptor / memcpy of read KiB", "%.2f"},
       {"step_ms", "LBM step ms", "%.2f"},
       {"step_share", "frame / step %", "%.2f"},
       {"adaptor_med_us", "adaptor median us", "%.1f"},
       {"memcpy_med_us", "memcpy median us", "%.1f"},
       {"extract_med_us", "extraction median us", "%.1f"},
       {"x_memcpy_med", "adaptor / memcpy (medians)", "%.2f"},
       {"written_med_us", "memcpy + write-back median us", "%.1f"},
       {"x_written_med", "adaptor / (memcpy + write-back) (medians)", "%.2f"},
       {"after_frame_us", "next step's extra after a frame us", "%.1f"},
       {"after_memcpy_us", "next step's extra after a memcpy us", "%.1f"},
       {"x_solver", "cost to the solver: adaptor / memcpy", "%.2f"},
       {"drops", "drops", "%.0f"}},
      {{"x_memcpy", "adaptor / memcpy", true, 1.5}});
  reporter.must_be_zero("drops");
  reporter.note(
      "Each timed operation follows one real D3Q19 step + compute_macroscopic() of povstream::lbm on the "
      "same 64^3 block (the fields are the solver's own); memcpy: into a preallocated buffer. LBM step: one "
      "step (stream, collide, boundaries; compute_macroscopic() untimed); frame / step: the adaptor's time "
      "per "
      "frame as a share of it.");
  const int rc = pb::run_main(argc, argv, reporter);
  MPI_Finalize();
  return rc;
}
