// Bytes on the wire of CellField masks against the raw flag field (issue 9's target: at most 1/8 of a u8
// field for a porous medium, less for sparse geometry), through the adaptor's own selection
// (select_flags) and the wire codec, per rank block of a decomposition; and the adaptor's time for it
// against a memcpy of the raw u8 field.
//
//   bench_cell_mask_bytes [NXxNYxNZ ...]      (default: 941x941x45 470x470x45 235x235x45)
//
// Geometry, generated (seeded, as lbm-mini's `porous { }`): "porous" random overlapping spheres of radius
// 4..10 covering 40 % of the cells; "porous-fine" radius 2..4, 40 %; "sparse" five box obstacles.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "cellfield.hpp"
#include "povstream.pb.h"
#include "povstream/wire/cell_mask.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1p-53; }
};

// u16 flags, x fastest, no ghost layer: 256 (NOSLIP) solid, 1 (FLUID) elsewhere.
std::vector<std::uint16_t> porous(const int n[3], double solid, double rmin, double rmax,
                                  std::uint64_t seed) {
  const std::size_t cells = std::size_t(n[0]) * n[1] * n[2];
  std::vector<std::uint16_t> f(cells, 1);
  std::size_t count = 0;
  SplitMix64 rng{seed};
  while (double(count) < solid * double(cells)) {
    double c[3];
    for (int a = 0; a < 3; ++a) c[a] = rng.uniform() * n[a];
    const double r = rmin + rng.uniform() * (rmax - rmin);
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(1, int(std::floor(c[a] - r)));
      hi[a] = std::min(n[a], int(std::ceil(c[a] + r)) + 1);
    }
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const double dx = x - 0.5 - c[0], dy = y - 0.5 - c[1], dz = z - 0.5 - c[2];
          if (dx * dx + dy * dy + dz * dz > r * r) continue;
          std::uint16_t& v = f[(std::size_t(z - 1) * n[1] + (y - 1)) * n[0] + (x - 1)];
          count += v != 256;
          v = 256;
        }
  }
  return f;
}

std::vector<std::uint16_t> sparse(const int n[3]) {
  std::vector<std::uint16_t> f(std::size_t(n[0]) * n[1] * n[2], 1);
  for (int o = 0; o < 5; ++o) {
    const int x0 = n[0] * (o + 1) / 7, y0 = n[1] * ((o * 3) % 5 + 1) / 7, w = std::max(2, n[0] / 40);
    for (int z = 1; z <= n[2]; ++z)
      for (int y = y0; y < std::min(n[1], y0 + w); ++y)
        for (int x = x0; x < std::min(n[0], x0 + w); ++x)
          f[(std::size_t(z - 1) * n[1] + (y - 1)) * n[0] + (x - 1)] = 256;
  }
  return f;
}

// One payload header as Frames writes it, for its size.
std::size_t header_bytes(const povstream::config::CellBox& b, std::uint64_t digest) {
  povstream::wire::Header h;
  h.set_version(povstream::wire::VERSION_CURRENT);
  h.set_run_id(0x1234567890abcdefull);
  h.set_rank(63);
  auto* p = h.mutable_payload();
  p->set_frame(1000);
  p->set_kind(povstream::wire::PAYLOAD_KIND_CELLFIELD);
  p->set_patch(0);
  p->set_encoding(povstream::wire::ENCODING_RUNS);
  p->set_type(povstream::wire::VALUE_TYPE_UINT8);
  p->set_components(1);
  auto* x = p->mutable_box();
  x->set_xlo(b.lo[0]), x->set_ylo(b.lo[1]), x->set_zlo(b.lo[2]), x->set_xhi(b.hi[0]), x->set_yhi(b.hi[1]),
      x->set_zhi(b.hi[2]);
  p->set_digest(digest);
  return h.ByteSizeLong();
}

void measure(const char* name, const int n[3], const std::vector<std::uint16_t>& flags) {
  const std::size_t cells = flags.size();
  std::size_t solid = 0;
  for (auto f : flags) solid += f == 256;
  std::vector<std::uint8_t> raw(cells);  // the same flags as a u8 field (what a raw payload would copy)
  for (std::size_t i = 0; i < cells; ++i) raw[i] = flags[i] == 256 ? 2 : 1;
  for (int parts : {1, 4, 8}) {  // parts x parts x 1 blocks
    std::size_t bulk = 0, headers = 0, runs_blocks = 0;
    double t_select = 0, t_copy = 0;
    std::vector<std::uint8_t> mask, out, copy;
    for (int by = 0; by < parts; ++by)
      for (int bx = 0; bx < parts; ++bx) {
        povstream::config::CellBox b;
        b.lo = {1 + n[0] * bx / parts, 1 + n[1] * by / parts, 1};
        b.hi = {n[0] * (bx + 1) / parts, n[1] * (by + 1) / parts, n[2]};
        povstream_patch p{};
        p.lo[0] = 1, p.lo[1] = 1, p.lo[2] = 1, p.hi[0] = n[0], p.hi[1] = n[1], p.hi[2] = n[2];
        p.data = flags.data();
        p.type = POVSTREAM_UINT16;
        p.components = 1;
        p.stride_x = 1, p.stride_y = n[0], p.stride_z = std::int64_t(n[0]) * n[1];
        const std::size_t m = std::size_t(b.cells());
        mask.resize(m);
        const std::uint32_t value = 256;
        const auto t0 = Clock::now();
        povstream::adaptor::select_flags(p, b, &value, 1, mask.data());
        const auto e = povstream::wire::encode_cell_mask(mask.data(), m, out);
        const std::uint64_t digest = povstream::wire::cell_mask_digest(e, out.data(), out.size());
        const auto t1 = Clock::now();
        // The raw u8 flag field of the block, as a field payload would copy it.
        copy.resize(m);
        const auto t2 = Clock::now();
        const std::size_t row = std::size_t(b.hi[0] - b.lo[0] + 1);
        std::uint8_t* dst = copy.data();
        for (int z = b.lo[2]; z <= b.hi[2]; ++z)
          for (int y = b.lo[1]; y <= b.hi[1]; ++y, dst += row)
            std::memcpy(dst, raw.data() + (std::size_t(z - 1) * n[1] + (y - 1)) * n[0] + (b.lo[0] - 1), row);
        const auto t3 = Clock::now();
        t_select += std::chrono::duration<double>(t1 - t0).count();
        t_copy += std::chrono::duration<double>(t3 - t2).count();
        bulk += out.size();
        headers += header_bytes(b, digest);
        runs_blocks += e == povstream::wire::ENCODING_RUNS;
      }
    const double u8 = double(cells);
    std::printf(
        "%-12s %4dx%4dx%3d %5.1f%% solid %3d blocks  u8 field %10.0f B  bitmask %9.0f B  wire %9zu B "
        "(+%6zu B headers) = 1/%.1f of u8 (with headers 1/%.1f)  RUNS in %zu/%d  select+encode %.1f ms, "
        "u8 memcpy %.1f ms\n",
        name, n[0], n[1], n[2], 100.0 * solid / cells, parts * parts, u8, std::ceil(u8 / 8), bulk, headers,
        u8 / bulk, u8 / (bulk + headers), runs_blocks, parts * parts, 1e3 * t_select, 1e3 * t_copy);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> sizes;
  for (int i = 1; i < argc; ++i) sizes.push_back(argv[i]);
  if (sizes.empty()) sizes = {"941x941x45", "470x470x45", "235x235x45"};
  for (const auto& s : sizes) {
    int n[3];
    if (std::sscanf(s.c_str(), "%dx%dx%d", &n[0], &n[1], &n[2]) != 3 || n[0] < 1 || n[1] < 1 || n[2] < 1) {
      std::fprintf(stderr, "bench_cell_mask_bytes: '%s' is not NXxNYxNZ\n", s.c_str());
      return 2;
    }
    measure("porous", n, porous(n, 0.4, 4, 10, 7));
    measure("porous-fine", n, porous(n, 0.4, 2, 4, 7));
    measure("sparse", n, sparse(n));
  }
  return 0;
}
