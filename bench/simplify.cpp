// Mesh simplification within a distance bound: for each bound, the triangles kept, the time of
// povstream::mesh::simplify, and the distance between the simplified and the marching-cubes mesh MEASURED
// both ways (every input vertex to the simplified surface; points of every simplified triangle on a
// barycentric grid to the input surface), and the simplified mesh2 include for POV-Ray.
//   bench_simplify --field sphere|gyroid --n N [--radius R] [--periods P] --bounds 0,0.1,0.5
//                  [--out-dir DIR] [--samples 4] [--angle 20] [--checks 4096]
// One JSON object per line on stdout (the report's `simplify` measure reads them).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "mesh_fields.hpp"
#include "povstream/mesh/marching_cubes.hpp"
#include "povstream/mesh/simplify.hpp"

namespace {

using namespace povstream;
using Vec = std::array<double, 3>;

double dot(const Vec& a, const Vec& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec sub(const Vec& a, const Vec& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}

// Distance point-triangle: the plane when the foot is inside, else the nearest edge.
double point_triangle(const Vec& p, const Vec& a, const Vec& b, const Vec& c) {
  auto segment = [&](const Vec& u, const Vec& v) {
    const Vec d = sub(v, u);
    const double t = std::clamp(dot(sub(p, u), d) / dot(d, d), 0.0, 1.0);
    const Vec q{u[0] + t * d[0] - p[0], u[1] + t * d[1] - p[1], u[2] + t * d[2] - p[2]};
    return dot(q, q);
  };
  double best = std::min({segment(a, b), segment(b, c), segment(c, a)});
  const Vec e1 = sub(b, a), e2 = sub(c, a);
  const Vec n{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  const double nn = dot(n, n);
  if (nn > 0) {
    const double h = dot(sub(p, a), n) / nn;
    const Vec w{p[0] - h * n[0] - a[0], p[1] - h * n[1] - a[1], p[2] - h * n[2] - a[2]};
    const double d00 = dot(e1, e1), d01 = dot(e1, e2), d11 = dot(e2, e2), d20 = dot(w, e1), d21 = dot(w, e2);
    const double den = d00 * d11 - d01 * d01;
    const double v = (d11 * d20 - d01 * d21) / den, u = (d00 * d21 - d01 * d20) / den;
    if (v >= 0 && u >= 0 && u + v <= 1) best = std::min(best, h * h * nn);
  }
  return std::sqrt(best);
}

// Triangles bucketed by the cells (of size h) their bounding boxes touch.
class Buckets {
 public:
  Buckets(const mesh::Mesh& m, double h) : m_(m), h_(h) {
    for (std::uint32_t i = 0; i < m.triangles.size(); ++i) {
      int lo[3], hi[3];
      for (int k = 0; k < 3; ++k) {
        double a = m.vertices[m.triangles[i][0]][k], b = m.vertices[m.triangles[i][1]][k],
               c = m.vertices[m.triangles[i][2]][k];
        lo[k] = cell(std::min({a, b, c}));
        hi[k] = cell(std::max({a, b, c}));
      }
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
          for (int x = lo[0]; x <= hi[0]; ++x) map_[key(x, y, z)].push_back(i);
    }
  }
  // The distance to the nearest triangle, searched within `limit` (infinity when none is that close).
  double distance(const Vec& p, double limit) const {
    double best = std::numeric_limits<double>::infinity();
    for (int z = cell(p[2] - limit); z <= cell(p[2] + limit); ++z)
      for (int y = cell(p[1] - limit); y <= cell(p[1] + limit); ++y)
        for (int x = cell(p[0] - limit); x <= cell(p[0] + limit); ++x) {
          const auto it = map_.find(key(x, y, z));
          if (it == map_.end()) continue;
          for (std::uint32_t i : it->second) {
            const auto& t = m_.triangles[i];
            best = std::min(best, point_triangle(p, m_.vertices[t[0]], m_.vertices[t[1]], m_.vertices[t[2]]));
          }
        }
    return best <= limit ? best : std::numeric_limits<double>::infinity();
  }

 private:
  int cell(double x) const { return int(std::floor(x / h_)); }
  static std::uint64_t key(int x, int y, int z) {
    return (std::uint64_t(std::uint32_t(x + (1 << 20))) << 42) ^ (std::uint64_t(std::uint32_t(y + (1 << 20))) << 21) ^
           std::uint64_t(std::uint32_t(z + (1 << 20)));
  }
  const mesh::Mesh& m_;
  double h_;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> map_;
};

std::vector<double> parse_list(const char* s) {
  std::vector<double> v;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) v.push_back(std::stod(item));
  return v;
}

constexpr const char* kUsage =
    "usage: bench_simplify --field sphere|gyroid --n N [--radius R] [--periods P] --bounds B1,B2,... "
    "[--out-dir DIR] [--samples K] [--angle DEGREES] [--checks C]\n"
    "  Meshes the field on an N^3 grid, simplifies the mesh to each distance bound (cells) and prints one\n"
    "  JSON object per bound: triangles kept, times, and the distance between the simplified and the\n"
    "  marching-cubes mesh measured both ways (K: barycentric samples per triangle edge, default 4).\n"
    "  --out-dir: writes each simplified mesh2 include there. --angle: the largest turn of a face normal a\n"
    "  collapse may make (default 20). --checks: distance checks per triangle at most (default 4096).\n";

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr, "bench_simplify: %s\n%s", why, kUsage);
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string field, out_dir;
  int n = 0, samples = 4, checks = 4096;
  double angle = 20;
  double radius = 0, periods = 8;
  std::vector<double> bounds;
  for (int i = 1; i < argc; ++i) {
    auto val = [&] {
      if (i + 1 >= argc) usage((std::string(argv[i]) + " needs a value").c_str());
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (!std::strcmp(argv[i], "--field")) field = val();
    else if (!std::strcmp(argv[i], "--n")) n = std::atoi(val());
    else if (!std::strcmp(argv[i], "--radius")) radius = std::atof(val());
    else if (!std::strcmp(argv[i], "--periods")) periods = std::atof(val());
    else if (!std::strcmp(argv[i], "--bounds")) bounds = parse_list(val());
    else if (!std::strcmp(argv[i], "--out-dir")) out_dir = val();
    else if (!std::strcmp(argv[i], "--samples")) samples = std::atoi(val());
    else if (!std::strcmp(argv[i], "--checks")) checks = std::atoi(val());
    else if (!std::strcmp(argv[i], "--angle")) angle = std::atof(val());
    else usage((std::string("unknown option ") + argv[i]).c_str());
  }
  if ((field != "sphere" && field != "gyroid") || n < 4 || bounds.empty() || samples < 1)
    usage("--field sphere|gyroid, --n >= 4, --bounds and --samples >= 1 are required");
  if (field == "sphere" && !(radius > 0)) radius = 0.4 * n;
  const std::vector<float> v = field == "sphere" ? bench::sphere_sdf(n, radius) : bench::gyroid(n, periods);
  mesh::VolumeView<float> view;
  view.values = v.data();
  view.dims = {n, n, n};
  mesh::ExtractOptions eo;
  eo.iso = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const mesh::Mesh in = mesh::extract(view, eo);
  const double mesh_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Buckets in_buckets(in, 1.0);
  for (double bound : bounds) {
    mesh::SimplifyOptions so;
    so.max_distance = bound;
    so.max_checks_per_triangle = checks;
    so.max_normal_angle = angle;
    mesh::SimplifyStats st;
    const auto t1 = std::chrono::steady_clock::now();
    const mesh::Mesh out = mesh::simplify(in, so, &st);
    const double simplify_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    // Measured, searched up to twice the bound (and at least one cell): beyond, the check reports inf.
    const double limit = std::max(2 * bound, 1.0);
    double in_to_out = 0, out_to_in = 0;
    if (bound > 0) {
      const Buckets out_buckets(out, std::max(1.0, bound));
      for (const auto& p : in.vertices) in_to_out = std::max(in_to_out, out_buckets.distance(p, limit));
      for (const auto& t : out.triangles)
        for (int i = 0; i <= samples; ++i)
          for (int j = 0; i + j <= samples; ++j) {
            const double a = double(i) / samples, b = double(j) / samples, c = 1 - a - b;
            const auto &p0 = out.vertices[t[0]], &p1 = out.vertices[t[1]], &p2 = out.vertices[t[2]];
            const Vec p{c * p0[0] + a * p1[0] + b * p2[0], c * p0[1] + a * p1[1] + b * p2[1],
                        c * p0[2] + a * p1[2] + b * p2[2]};
            out_to_in = std::max(out_to_in, in_buckets.distance(p, limit));
          }
    }
    std::string inc;
    if (!out_dir.empty()) {
      std::ostringstream name;
      name << out_dir << "/" << field << "_" << bound << ".inc";
      inc = name.str();
      const std::string text = mesh::mesh2_sdl(out);
      std::ofstream(inc, std::ios::binary).write(text.data(), std::streamsize(text.size()));
    }
    std::printf(
        "{\"field\": \"%s\", \"n\": %d, \"bound\": %g, \"triangles_in\": %zu, \"triangles\": %zu, \"vertices\": %zu, "
        "\"mesh_s\": %.6f, \"simplify_s\": %.6f, \"input_to_output\": %.6g, \"output_to_input\": %.6g, "
        "\"rejected_topology\": %zu, \"rejected_distance\": %zu, \"rejected_normal\": %zu, \"inc\": \"%s\"}\n",
        field.c_str(), n, bound, in.triangles.size(), out.triangles.size(), out.vertices.size(), mesh_s, simplify_s,
        in_to_out, out_to_in, st.rejected_topology, st.rejected_distance, st.rejected_normal, inc.c_str());
    std::fflush(stdout);
  }
  return 0;
}
