// Table 1: what the adaptor costs a solver rank per frame, against a plain memcpy of the bytes it ships.
//
// The real adaptor (SerialComm, no MPI) is connected over tcp://127.0.0.1 to a real ROUTER socket that a
// child process drains and that acknowledges as the server does (the server is another process in a real
// run too). One frame = begin_frame + put_field
// + end_frame on a 64^3 block with one ghost layer (66^3 allocation), timed on the solver's thread. After
// each frame the benchmark waits (untimed) until the drain has received every shipped byte and ZeroMQ has
// freed them, so the queue never fills (drops are counted and must be 0) and the network threads are idle
// while the next operation is timed. Baselines, in the same loop, in an order shuffled every iteration (what
// runs first after the network moved a frame finds the caches that frame disturbed; the shuffle spreads that
// over all operations):
//   memcpy   memcpy of exactly the shipped bytes into a preallocated, already touched buffer
//   read     memcpy of the bytes the adaptor reads (3x the shipped bytes for a vector field's norm)
//   fresh    malloc + memcpy of the shipped bytes (the adaptor allocates every patch; free is untimed,
//            as the adaptor's free runs on ZeroMQ's I/O thread)
//   extract  the adaptor's own extraction loops (a copy of adaptor/src/extract.cpp's, compiled with the same
//            flags) into a preallocated buffer: row-wise copies of the box, or the norm of the vector.
//            Built for the x86-64 baseline (SSE2), and again for AVX2 and AVX-512: the adaptor compiles its
//            norm as target_clones(avx512f, avx2, default), so on an AVX-512 CPU the AVX-512 column is what
//            it runs, and adaptor - extract AVX-512 is what allocation, protobuf and ZeroMQ add.
#include <immintrin.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <thread>

#include "adaptor_bench.hpp"
#include "bench_common.hpp"
#include "extract.hpp"  // adaptor/src: the adaptor's own extraction, for the "adaptor's copy" baseline
#include "povstream/adaptor.hpp"

namespace pb = povstream::bench;
using pb::drain;

namespace {

constexpr int kN = 64;  // interior cells per dimension
constexpr int kGhost = 1;
constexpr int kAlloc = kN + 2 * kGhost;

// CPU time of the calling thread: on 2 vCPUs shared with ZeroMQ's I/O threads and the drain (the
// "server" of this benchmark), the solver's thread is preempted while they copy the frame through TCP;
// its own CPU time is what the adaptor costs the solver.
double thread_cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Bulk bytes every adaptor of this program has shipped so far (the drain's counter must reach it).
std::uint64_t g_shipped_total = 0;

pb::TempDir& scratch() {
  static pb::TempDir d("adaptor");
  return d;
}

struct Case {
  const char* field;  // FIELD_DENS (scalar) or FIELD_VELOCITY (3 components, shipped as the norm)
  const char* z;      // the DensField's z range: the whole block, Listing 4's slice, or a slab
  int zlo, zhi;       // the cells of that range in z
  povstream_value_type type;
  int components;
  int interleaved;  // 1: AoS (component fastest), 0: SoA (one component plane after the other)
};

std::string prm_for(const Case& c) {
  const bool vel = std::string(c.field) == "FIELD_VELOCITY";
  return pb::densfield_prm(c.field, c.z, vel ? "0..0.1" : "0.9..1.1");
}

template <class T>
std::vector<T> make_block(const Case& c) {
  std::vector<T> v(static_cast<std::size_t>(kAlloc) * kAlloc * kAlloc * c.components);
  pb::Rng rng(42);
  for (auto& x : v)
    x = static_cast<T>(c.components == 1 ? rng.uniform(0.95, 1.05) : rng.uniform(-0.05, 0.05));
  return v;
}

// The extraction loops of adaptor/src/extract.cpp (norm accumulated in double, stored as T; SoA, AoS with
// stride 3, generic strides; without its range check of double norms, fused into its loops, which costs the
// interleaved double norm a little), for `extract`: built for the x86-64 baseline (SSE2, the adaptor's
// "default" clone), and again for AVX2 and AVX-512 (its other two clones).
template <class T>
inline __attribute__((always_inline)) void extract_loops(const povstream_patch& p, int zlo, int zhi, T* out) {
  const T* base = static_cast<const T*>(p.data);
  auto at = [&](int i, int j, int k) {
    return base + (i - p.lo[0] + p.ghost) * p.stride_x + (j - p.lo[1] + p.ghost) * p.stride_y +
           (k - p.lo[2] + p.ghost) * p.stride_z;
  };
  const int nx = kN;
  for (int k = zlo; k <= zhi; ++k)
    for (int j = 1; j <= kN; ++j, out += nx) {
      const T* row = at(1, j, k);
      if (p.components == 1) {
        std::memcpy(out, row, sizeof(T) * nx);
      } else if (p.stride_x == 1) {
        const T* __restrict x = row, * __restrict y = row + p.stride_c, * __restrict z = row + 2 * p.stride_c;
        T* __restrict o = out;
        for (int i = 0; i < nx; ++i) {
          const double a = x[i], b = y[i], c = z[i];
          o[i] = static_cast<T>(std::sqrt(a * a + b * b + c * c));
        }
      } else if (p.stride_x == 3 && p.stride_c == 1) {  // interleaved xyz: extract.cpp's AoS path
        const T* __restrict v = row;
        T* __restrict o = out;
        for (int i = 0; i < nx; ++i) {
          const double a = v[3 * i], b = v[3 * i + 1], c = v[3 * i + 2];
          o[i] = static_cast<T>(std::sqrt(a * a + b * b + c * c));
        }
      } else {
        T* __restrict o = out;
        for (int i = 0; i < nx; ++i) {
          const T* v = row + i * p.stride_x;
          const double a = v[0], b = v[p.stride_c], c = v[2 * p.stride_c];
          o[i] = static_cast<T>(std::sqrt(a * a + b * b + c * c));
        }
      }
    }
}

template <class T>
void extract_ref(const povstream_patch& p, int zlo, int zhi, T* out) {
  extract_loops(p, zlo, zhi, out);
}
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define POVSTREAM_BENCH_ISA 1
template <class T>
__attribute__((target("avx2,fma"))) void extract_avx2(const povstream_patch& p, int zlo, int zhi, T* out) {
  extract_loops(p, zlo, zhi, out);
}
template <class T>
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl,prefer-vector-width=512"))) void extract_avx512(
    const povstream_patch& p, int zlo, int zhi, T* out) {
  extract_loops(p, zlo, zhi, out);
}
bool has_avx512() {
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
}
bool has_avx2() {
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
#endif

// Untimed, after every operation that writes through the caches: writes its dirty lines back to memory
// (clwb), so that no operation pays for another's write-backs. This loop leaves up to ~12 MiB dirty per
// iteration (memcpys, malloc+memcpy, three extract variants); without the step the streaming stores of
// whatever runs next compete with those write-backs (POVSTREAM_BENCH_WRITE_BACK=0 turns it off; the A/B is
// in docs/BENCHMARKS.md). Streaming stores leave nothing dirty, so the adaptor's frame and its unsent
// extraction need no write-back. Only outputs of 512 KiB and more: clwb also evicts, which slows a small
// memcpy that would otherwise hit L1/L2, and makes no difference to one that does not fit anyway
// (build/bin/probe_writeback).
constexpr std::size_t kWriteBackFrom = std::size_t(512) << 10;
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target("clwb"))) void write_back_lines(const void* p, std::size_t bytes) {
  const auto* c = static_cast<const char*>(p);
  for (std::size_t o = 0; o < bytes; o += 64) _mm_clwb(const_cast<char*>(c + o));
  _mm_sfence();
}
void write_back(const void* p, std::size_t bytes) {
  static const bool on = [] {
    const char* e = std::getenv("POVSTREAM_BENCH_WRITE_BACK");
    return __builtin_cpu_supports("clwb") && !(e && std::string(e) == "0");
  }();
  if (on && bytes >= kWriteBackFrom) write_back_lines(p, bytes);
}
#else
void write_back(const void*, std::size_t) {}
#endif

void wait_drained(const povstream::Adaptor& a) {
  while (drain().bulk_bytes() < g_shipped_total || a.stats().bytes_in_flight > 0)
    std::this_thread::sleep_for(std::chrono::microseconds(20));
}

template <class T>
void BM_Frame(benchmark::State& state, Case c) {
  const auto block = make_block<T>(c);
  auto a = pb::open_adaptor(scratch().file("adaptor.prm", prm_for(c)), kN);

  povstream_patch patch;
  const int lo[3] = {1, 1, 1}, hi[3] = {kN, kN, kN};
  povstream_patch_contiguous(&patch, lo, hi, kGhost, block.data(), c.type, c.components, c.interleaved);
  const std::size_t cells = static_cast<std::size_t>(kN) * kN * (c.zhi - c.zlo + 1);
  const std::size_t shipped = cells * sizeof(T);
  const std::size_t read = cells * c.components * sizeof(T);  // what the adaptor reads of the block
  std::vector<std::uint8_t> dst(read, 1);                     // preallocated and touched
  const auto* src = reinterpret_cast<const std::uint8_t*>(block.data());

  const int zlo = c.zlo, zhi = c.zhi;
  std::vector<T> ref(cells);
  extract_ref(patch, zlo, zhi, ref.data());
  double t_cpu = 0;  // CPU time of the solver's thread in the adaptor (excludes waiting for a core)
  double t_adaptor = 0, t_memcpy = 0, t_read = 0, t_own = 0, t_fresh = 0, t_extract = 0, t_avx2 = 0,
         t_avx512 = 0;
  std::uint64_t drops = 0, step = 0, frames = 0;
  auto frame = [&] {
    const double c0 = thread_cpu_seconds();
    const auto f = pb::timed_frame(*a, static_cast<std::int64_t>(step++), c.field, patch);
    t_cpu += thread_cpu_seconds() - c0;
    drops += f.dropped;
    if (!f.dropped && f.sent != shipped)
      state.SkipWithError(
          ("shipped " + std::to_string(f.sent) + " bytes, expected " + std::to_string(shipped)).c_str());
    g_shipped_total += f.sent;
    wait_drained(*a);  // untimed: the next frame starts with an empty queue and idle network threads
    return f.seconds;
  };
  auto copy = [&] {
    const auto t0 = pb::Clock::now();
    std::memcpy(dst.data(), src, shipped);
    benchmark::ClobberMemory();
    const double t = pb::seconds_since(t0);
    write_back(dst.data(), shipped);
    return t;
  };
  // The bytes the adaptor has to read (3 components per shipped norm): shipping the components instead
  // of their norm could cost no less than this.
  auto copy_read = [&] {
    const auto t0 = pb::Clock::now();
    std::memcpy(dst.data(), src, read);
    benchmark::ClobberMemory();
    const double t = pb::seconds_since(t0);
    write_back(dst.data(), read);
    return t;
  };
  // The adaptor's own extraction (streaming stores) into a preallocated buffer that is never sent.
  povstream::config::CellBox config_box;
  config_box.lo = {1, 1, zlo}, config_box.hi = {kN, kN, zhi};
  // Aligned to a cache line, as the adaptor's send buffers are: a vector's heap block starts 16 bytes into a
  // line, and every row's partial first and last lines would then be stored through the cache and written
  // back after the timed window, which makes this copy look cheaper than the adaptor's.
  const std::unique_ptr<T, decltype(&std::free)> own(
      static_cast<T*>(std::aligned_alloc(64, (cells * sizeof(T) + 63) / 64 * 64)), &std::free);
  std::memset(own.get(), 0, cells * sizeof(T));
  auto own_copy = [&] {
    const auto t0 = pb::Clock::now();
    povstream::adaptor::extract(patch, config_box, own.get());
    benchmark::ClobberMemory();
    return pb::seconds_since(t0);
  };
  auto fresh = [&] {
    const auto t0 = pb::Clock::now();
    auto* p = static_cast<std::uint8_t*>(std::malloc(shipped));
    std::memcpy(p, src, shipped);
    benchmark::DoNotOptimize(p);
    benchmark::ClobberMemory();
    const double t = pb::seconds_since(t0);
    write_back(p, shipped);
    std::free(p);
    return t;
  };
  auto extract = [&] {
    const auto t0 = pb::Clock::now();
    extract_ref(patch, zlo, zhi, ref.data());
    benchmark::ClobberMemory();
    const double t = pb::seconds_since(t0);
    write_back(ref.data(), shipped);
    return t;
  };
  // The same loops built for AVX2 / AVX-512 (0 where the CPU lacks them).
  auto extract_isa = [&](int isa) {
#ifdef POVSTREAM_BENCH_ISA
    if (isa == 2 ? !has_avx512() : !has_avx2()) return 0.0;
    const auto t0 = pb::Clock::now();
    if (isa == 2)
      extract_avx512(patch, zlo, zhi, ref.data());
    else
      extract_avx2(patch, zlo, zhi, ref.data());
    benchmark::ClobberMemory();
    const double t = pb::seconds_since(t0);
    write_back(ref.data(), shipped);
    return t;
#else
    (void)isa;
    return 0.0;
#endif
  };
  // Warm-up: first touches of the allocator's pages and of ZeroMQ's buffers.
  for (int i = 0; i < 3; ++i) frame(), copy(), fresh(), extract();

  pb::Order<8> order;
  for (auto _ : state) {
    double ta = 0;
    for (int op : order.next()) switch (op) {
        case 0:
          ta = frame();
          break;
        case 1:
          t_memcpy += copy();
          break;
        case 2:
          t_fresh += fresh();
          break;
        case 3:
          t_extract += extract();
          break;
        case 4:
          t_avx2 += extract_isa(1);
          break;
        case 5:
          t_read += copy_read();
          break;
        case 6:
          t_own += own_copy();
          break;
        default:
          t_avx512 += extract_isa(2);
          break;
      }
    ++frames;
    t_adaptor += ta;
    state.SetIterationTime(ta);
  }
  a->close();
  const double n = static_cast<double>(frames);
  state.counters["shipped_KiB"] = shipped / 1024.0;
  state.counters["read_KiB"] = cells * c.components * sizeof(T) / 1024.0;
  state.counters["adaptor_us"] = 1e6 * t_adaptor / n;
  state.counters["memcpy_us"] = 1e6 * t_memcpy / n;
  state.counters["memcpy_read_us"] = 1e6 * t_read / n;
  state.counters["own_copy_us"] = 1e6 * t_own / n;
  state.counters["x_memcpy_read"] = t_adaptor / t_read;
  state.counters["fresh_us"] = 1e6 * t_fresh / n;
  state.counters["extract_us"] = 1e6 * t_extract / n;
  state.counters["x_extract"] =
      t_adaptor / (t_avx512 > 0 ? t_avx512 : t_extract);  // what the adaptor runs here
  state.counters["extract_avx2_us"] = 1e6 * t_avx2 / n;
  state.counters["extract_avx512_us"] = 1e6 * t_avx512 / n;
  state.counters["adaptor_GBps"] = shipped * n / t_adaptor / 1e9;
  state.counters["x_memcpy"] = t_adaptor / t_memcpy;
  state.counters["adaptor_cpu_us"] = 1e6 * t_cpu / n;
  state.counters["x_memcpy_cpu"] = t_cpu / t_memcpy;
  state.counters["x_fresh"] = t_adaptor / t_fresh;
  state.counters["drops"] = static_cast<double>(drops);
  state.SetBytesProcessed(static_cast<std::int64_t>(shipped * frames));
}

void register_all() {
  const char* whole = "0..'domainZ'";
  const char* slice = "32..32";  // Listing 4: the plane z = const
  // Slabs of 4 and 16 planes: the scalar frame's cost between a slice and the whole block (make report's
  // time against bytes shipped).
  const char* slab4 = "31..34";
  const char* slab16 = "25..40";
  struct Named {
    const char* name;
    Case c;
  };
  // BENCH_FRAMES=N (environment) sets the frames per case: N, and 4 N for up to 4 planes (default 500).
  const char* frames_env = std::getenv("BENCH_FRAMES");
  const int frames = frames_env ? std::max(1, std::atoi(frames_env)) : 500;
  for (auto type : {POVSTREAM_FLOAT64, POVSTREAM_FLOAT32}) {
    const std::string t = type == POVSTREAM_FLOAT64 ? "f64" : "f32";
    const Named cases[] = {
        {"dens_whole", {"FIELD_DENS", whole, 1, kN, type, 1, 1}},
        {"vel_soa_whole", {"FIELD_VELOCITY", whole, 1, kN, type, 3, 0}},
        {"vel_aos_whole", {"FIELD_VELOCITY", whole, 1, kN, type, 3, 1}},
        {"vel_soa_slice", {"FIELD_VELOCITY", slice, kN / 2, kN / 2, type, 3, 0}},
        {"vel_aos_slice", {"FIELD_VELOCITY", slice, kN / 2, kN / 2, type, 3, 1}},
        {"dens_slice", {"FIELD_DENS", slice, kN / 2, kN / 2, type, 1, 1}},
        {"dens_slab4", {"FIELD_DENS", slab4, 31, 34, type, 1, 1}},
        {"dens_slab16", {"FIELD_DENS", slab16, 25, 40, type, 1, 1}},
    };
    for (const auto& n : cases) {
      auto* b =
          type == POVSTREAM_FLOAT64
              ? benchmark::RegisterBenchmark(("Adaptor/" + t + "/" + n.name).c_str(), BM_Frame<double>, n.c)
              : benchmark::RegisterBenchmark(("Adaptor/" + t + "/" + n.name).c_str(), BM_Frame<float>, n.c);
      // A fixed number of frames: each one waits untimed for the courier (up to 1 ms) and the drain, so
      // a minimum of timed seconds would mean minutes of waiting for the few-microsecond slices.
      const bool small = n.c.zhi - n.c.zlo < 4;
      b->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(small ? 4 * frames : frames);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  drain().start();  // before any thread exists
  register_all();
  pb::TableReporter reporter(
      "Adaptor time per frame (64^3 block, 1 ghost layer) vs memcpy of the shipped bytes",
      {{"shipped_KiB", "shipped KiB", "%.0f"},
       {"read_KiB", "read KiB", "%.0f"},
       {"adaptor_us", "adaptor us", "%.1f"},
       {"adaptor_cpu_us", "adaptor CPU us", "%.1f"},
       {"memcpy_us", "memcpy us", "%.1f"},
       {"memcpy_read_us", "memcpy of read KiB us", "%.1f"},
       {"own_copy_us", "adaptor's extraction, unsent buffer us", "%.1f"},
       {"x_memcpy_read", "adaptor / memcpy of read KiB", "%.2f"},
       {"fresh_us", "malloc+memcpy us", "%.1f"},
       {"extract_us", "extract only us", "%.1f"},
       {"extract_avx2_us", "extract AVX2 us", "%.1f"},
       {"extract_avx512_us", "extract AVX-512 us", "%.1f"},
       {"adaptor_GBps", "adaptor GB/s", "%.2f"},
       {"x_fresh", "adaptor / (malloc+memcpy)", "%.2f"},
       {"x_extract", "adaptor / extract AVX-512", "%.2f"},
       {"drops", "drops", "%.0f"}},
      {{"x_memcpy", "adaptor / memcpy", true, 1.5}, {"x_memcpy_cpu", "adaptor CPU / memcpy", true, 1.5}});
  reporter.must_be_zero("drops");
  reporter.note(
      "memcpy: into a preallocated, touched buffer. malloc+memcpy: into a fresh malloc'd buffer (free "
      "untimed). "
      "extract only: the adaptor's extraction loops (copy rows, or the norm) into a preallocated buffer, "
      "built for the x86-64 baseline (SSE2); extract AVX2 / AVX-512: the same loops built for those "
      "instruction sets (the adaptor's norm is target_clones(avx512f, avx2, default): on an AVX-512 CPU it "
      "runs the AVX-512 one).");
  reporter.note(
      "read KiB: what the adaptor reads from the solver's block (3 components for velocity), shipped KiB: "
      "what it copies out (the norm for velocity). memcpy of read KiB: a memcpy of what it reads, the "
      "least that shipping the three components instead of their norm could cost the solver.");
  return pb::run_main(argc, argv, reporter);
}
