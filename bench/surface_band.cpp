// The free surface's band encoding on the rank, against shipping the dense fill levels: the adaptor's
// own steps (classify_band: the liquid mask, the band, the dilations; the two masks encoded for the wire;
// the band's values gathered) timed against a memcpy of the dense block, and the bytes that travel
// against the dense block's. Fields are dam-like: a water column with a wavy top and a few droplets, the
// interface one or two cells thick, the rest exactly 0 or 1 (as a free-surface LBM keeps it). Times are
// the median CPU time of this thread over repetitions (the copy of the dense block is timed the same way).
//
//   bench_surface_band [N ...]      (default: 64 128 256: N^3 blocks, one rank's block each)
//   bench_surface_band --ranks 8 256   (a 256^3 domain cut into 2x2x2 blocks: the cost per rank)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "dam_field.hpp"
#include "povstream.pb.h"
#include "povstream/wire/cell_mask.hpp"
#include "surface.hpp"

namespace {

// CPU time of this thread: on a loaded machine (other processes on the same cores) wall time measures the
// neighbours; both sides of the comparison are timed the same way.
double cpu_now() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

struct Result {
  double encode_s = 0, memcpy_s = 0;
  std::size_t bytes = 0, dense = 0, band_cells = 0, cells = 0;
};

Result measure(const std::vector<float>& f, int n, const povstream::config::CellBox& b, int reps) {
  const povstream_patch p = povstream::bench::cube_patch(f, n, b);
  povstream::adaptor::SurfaceBand band;
  std::vector<std::uint8_t> enc, out;
  std::vector<double> enc_t, copy_t;
  Result r;
  r.cells = std::size_t(b.cells());
  r.dense = r.cells * sizeof(float);
  std::vector<float> dense(r.cells);
  for (int rep = 0; rep < reps; ++rep) {
    const double t0 = cpu_now();
    povstream::adaptor::classify_band(p, b, {n, n, n}, 0.5, false, band);
    std::size_t bytes = 0;
    for (const auto* m : {&band.liquid, &band.band}) {
      povstream::wire::encode_cell_mask(m->data(), m->size(), enc);
      bytes += enc.size();
    }
    out.resize(band.band_cells * sizeof(float));
    povstream::adaptor::gather_band_values(p, b, band.band, out.data());
    bytes += out.size();
    const double t1 = cpu_now();
    // The dense alternative: the block's values copied once (rows of the whole-domain array).
    const auto s = b.size();
    std::size_t at = 0;
    for (int k = b.lo[2]; k <= b.hi[2]; ++k)
      for (int j = b.lo[1]; j <= b.hi[1]; ++j, at += s[0])
        std::memcpy(dense.data() + at, f.data() + (std::size_t(k - 1) * n + (j - 1)) * n + (b.lo[0] - 1),
                    s[0] * sizeof(float));
    const double t2 = cpu_now();
    enc_t.push_back(t1 - t0);
    copy_t.push_back(t2 - t1);
    r.bytes = bytes;
    r.band_cells = band.band_cells;
  }
  std::sort(enc_t.begin(), enc_t.end());
  std::sort(copy_t.begin(), copy_t.end());
  r.encode_s = enc_t[enc_t.size() / 2];
  r.memcpy_s = copy_t[copy_t.size() / 2];
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes;
  int ranks = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--ranks" && i + 1 < argc)
      ranks = std::atoi(argv[++i]);
    else
      sizes.push_back(std::atoi(argv[i]));
  }
  if (sizes.empty()) sizes = {64, 128, 256};
  std::printf(
      "| domain | blocks | cells per block | band cells | dense bytes | band bytes | ratio | encode ms | "
      "memcpy ms | encode / memcpy |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (int n : sizes) {
    const auto f = povstream::bench::dam(n, 0.3);
    std::vector<povstream::config::CellBox> blocks;
    const int cut = ranks >= 8 ? 2 : 1, h = n / cut;
    for (int z = 0; z < cut; ++z)
      for (int y = 0; y < cut; ++y)
        for (int x = 0; x < cut; ++x) {
          povstream::config::CellBox b;
          b.lo = {1 + x * h, 1 + y * h, 1 + z * h};
          b.hi = {x + 1 == cut ? n : (x + 1) * h, y + 1 == cut ? n : (y + 1) * h,
                  z + 1 == cut ? n : (z + 1) * h};
          blocks.push_back(b);
        }
    Result sum;
    double worst = 0, worst_copy = 0;
    for (const auto& b : blocks) {
      const Result r = measure(f, n, b, n >= 256 ? 5 : 11);
      sum.bytes += r.bytes, sum.dense += r.dense, sum.band_cells += r.band_cells, sum.cells += r.cells;
      if (r.encode_s > worst) worst = r.encode_s, worst_copy = r.memcpy_s;
    }
    std::printf("| %d^3 | %zu | %zu | %zu | %zu | %zu | %.4f | %.2f | %.2f | %.1f |\n", n, blocks.size(),
                sum.cells / blocks.size(), sum.band_cells, sum.dense, sum.bytes,
                double(sum.bytes) / sum.dense, 1e3 * worst, 1e3 * worst_copy, worst / worst_copy);
  }
  return 0;
}
