// gen_cells: a seeded synthetic flag field (u8, x fastest) for the CellField benchmarks and render tests.
//   gen_cells porous X Y Z SOLID SEED RADIUS OUT   random overlapping spheres (radius RADIUS cells) added
//                                                  until the solid fraction reaches SOLID; solid cells = 1
//   gen_cells random X Y Z SOLID SEED OUT          every cell solid with probability SOLID (no structure)
//   gen_cells sparse X Y Z COUNT SEED OUT          COUNT box obstacles of 3..12 cells per side
//   gen_cells enclosed X Y Z OUT                   one solid block, 2 cells from every face
// Prints the solid fraction.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

namespace {

int usage() {
  std::fprintf(stderr,
               "usage: gen_cells porous X Y Z SOLID SEED RADIUS OUT | random X Y Z SOLID SEED OUT |\n"
               "       gen_cells sparse X Y Z COUNT SEED OUT | enclosed X Y Z OUT\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 6) return usage();
  const std::string mode = argv[1];
  const long X = std::atol(argv[2]), Y = std::atol(argv[3]), Z = std::atol(argv[4]);
  if (X < 1 || Y < 1 || Z < 1) return usage();
  const std::size_t n = std::size_t(X) * Y * Z;
  std::vector<std::uint8_t> m(n, 0);
  auto at = [&](long i, long j, long k) { return (std::size_t(k) * Y + j) * X + i; };
  std::size_t solid = 0;
  std::string out;
  if (mode == "porous" && argc == 9) {
    const double target = std::atof(argv[5]);
    const double r = std::atof(argv[7]);
    out = argv[8];
    std::mt19937_64 rng(std::strtoull(argv[6], nullptr, 10));
    std::uniform_real_distribution<double> ux(0, X), uy(0, Y), uz(0, Z);
    const long ri = long(std::ceil(r));
    while (double(solid) < target * double(n)) {
      const double cx = ux(rng), cy = uy(rng), cz = uz(rng);
      for (long k = std::max(0L, long(cz) - ri); k <= std::min(Z - 1, long(cz) + ri); ++k)
        for (long j = std::max(0L, long(cy) - ri); j <= std::min(Y - 1, long(cy) + ri); ++j)
          for (long i = std::max(0L, long(cx) - ri); i <= std::min(X - 1, long(cx) + ri); ++i) {
            const double dx = i + 0.5 - cx, dy = j + 0.5 - cy, dz = k + 0.5 - cz;
            if (dx * dx + dy * dy + dz * dz <= r * r && !m[at(i, j, k)]) {
              m[at(i, j, k)] = 1;
              ++solid;
            }
          }
    }
  } else if (mode == "random" && argc == 8) {
    const double p = std::atof(argv[5]);
    out = argv[7];
    std::mt19937_64 rng(std::strtoull(argv[6], nullptr, 10));
    std::bernoulli_distribution b(p);
    for (auto& c : m) solid += (c = b(rng));
  } else if (mode == "sparse" && argc == 8) {
    const long count = std::atol(argv[5]);
    out = argv[7];
    std::mt19937_64 rng(std::strtoull(argv[6], nullptr, 10));
    std::uniform_int_distribution<long> side(3, 12);
    for (long o = 0; o < count; ++o) {
      const long sx = std::min(X, side(rng)), sy = std::min(Y, side(rng)), sz = std::min(Z, side(rng));
      const long x0 = std::uniform_int_distribution<long>(0, X - sx)(rng);
      const long y0 = std::uniform_int_distribution<long>(0, Y - sy)(rng);
      const long z0 = std::uniform_int_distribution<long>(0, Z - sz)(rng);
      for (long k = z0; k < z0 + sz; ++k)
        for (long j = y0; j < y0 + sy; ++j)
          for (long i = x0; i < x0 + sx; ++i) m[at(i, j, k)] = 1;
    }
    for (auto c : m) solid += c;
  } else if (mode == "enclosed" && argc == 6) {
    out = argv[5];
    for (long k = 2; k < Z - 2; ++k)
      for (long j = 2; j < Y - 2; ++j)
        for (long i = 2; i < X - 2; ++i) m[at(i, j, k)] = 1;
    for (auto c : m) solid += c;
  } else {
    return usage();
  }
  FILE* f = std::fopen(out.c_str(), "wb");
  if (!f || std::fwrite(m.data(), 1, n, f) != n || std::fclose(f) != 0) {
    std::perror(out.c_str());
    return 1;
  }
  std::printf("%s: %ldx%ldx%ld, %zu solid cells (%.1f %%)\n", out.c_str(), X, Y, Z, solid, 100.0 * solid / n);
  return 0;
}
