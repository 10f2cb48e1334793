// The machine facts behind bench_adaptor's write-back step (docs/BENCHMARKS.md, "The adaptor"), as a plain
// program:
//   1. a 2 MiB streaming-store copy run right after a 2 MiB memcpy pays for writing that memcpy's dirty
//      lines back; after a memcpy whose lines were written back (clwb) it does not;
//   2. clwb also evicts here: a small memcpy into a written-back buffer loses its L1/L2 hits, a large one
//      (which did not fit anyway) does not change;
//   3. what one steady_clock::now() costs (the adaptor times its own calls with two of them).
// Usage: build/bin/probe_writeback   (x86-64 with AVX-512F and CLWB; ~2 s)
#include <immintrin.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <initializer_list>

namespace {

using Clock = std::chrono::steady_clock;

template <class F>
double micros(F f) {
  const auto t0 = Clock::now();
  f();
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

__attribute__((target("avx512f"))) void stream_copy(char* d, const char* s, std::size_t n) {
  for (std::size_t o = 0; o < n; o += 64)
    _mm512_stream_si512(reinterpret_cast<__m512i*>(d + o), _mm512_loadu_si512(s + o));
  _mm_sfence();
}

__attribute__((target("clwb"))) void write_back(char* p, std::size_t n) {
  for (std::size_t o = 0; o < n; o += 64) _mm_clwb(p + o);
  _mm_sfence();
}

char* buffer(std::size_t n, int fill) {
  auto* p = static_cast<char*>(std::aligned_alloc(4096, n));
  std::memset(p, fill, n);
  return p;
}

}  // namespace

int main() {
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx512f") || !__builtin_cpu_supports("clwb")) {
    std::puts("probe_writeback: needs AVX-512F and CLWB");
    return 0;
  }
  constexpr std::size_t kBig = std::size_t(2) << 20;
  char *src = buffer(kBig, 1), *nt = buffer(kBig, 2), *mc = buffer(kBig, 3);
  constexpr int kIter = 200;
  for (bool clean : {false, true}) {
    double t_mc = 0, t_nt = 0;
    for (int i = 0; i < kIter; ++i) {
      t_mc += micros([&] { std::memcpy(mc, src, kBig); });
      if (clean) write_back(mc, kBig);  // untimed
      t_nt += micros([&] { stream_copy(nt, src, kBig); });
    }
    std::printf("2 MiB: memcpy %.1f us, then a streaming copy %.1f us (%s)\n", t_mc / kIter, t_nt / kIter,
                clean ? "memcpy's lines written back in between" : "right after the memcpy");
  }
  for (std::size_t n : {std::size_t(32) << 10, std::size_t(1) << 20, kBig}) {
    const int iter = n < (std::size_t(1) << 20) ? 20000 : 500;
    double plain = 0, after = 0;
    for (int i = 0; i < iter; ++i) plain += micros([&] { std::memcpy(mc, src, n); });
    for (int i = 0; i < iter; ++i) {
      after += micros([&] { std::memcpy(mc, src, n); });
      write_back(mc, n);
    }
    std::printf("%zu KiB memcpy: %.2f us, into a written-back buffer %.2f us\n", n >> 10, plain / iter,
                after / iter);
  }
  constexpr int kNow = 10000000;
  Clock::time_point last;
  const double t = micros([&] {
    for (int i = 0; i < kNow; ++i) last = Clock::now();
  });
  std::printf("steady_clock::now(): %.1f ns (%lld)\n", 1e3 * t / kNow,
              static_cast<long long>(last.time_since_epoch().count() % 2));
  std::free(src), std::free(nt), std::free(mc);
  return 0;
}
