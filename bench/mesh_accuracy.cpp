// Accuracy of povstream::mesh::extract against analytic spheres, printed as markdown tables
// (docs/BENCHMARKS.md, section "Meshing"):
//   1. a sphere from its exact signed distance: vertex error against the bound of linear interpolation
//      (h^2 / 8R), area and enclosed volume;
//   2. a sphere given as fill levels (volume fractions): vertex and normal errors at several radii, the
//      3x3x3 Sobel gradient against central differences and against the exact normals given per sample.
//   bench_mesh_accuracy [--sub 16]
//   bench_mesh_accuracy --convergence 16,32,64,128
//       per grid size, an exact SDF sphere (R = 0.4 of the box) and a gyroid (2 periods across the box),
//       float32 samples: vertex distance to the exact surface against h^2/8R (R the smallest radius of
//       curvature on the surface), and the gradient normals' angle to the exact ones; JSON lines.
//   bench_mesh_accuracy --inc FILE.inc --field sphere|gyroid --n N
//       a mesh2 include of bench_mesh --raw's N^3 volume (povstream mesh or bench_mesh --vtk-inc) read
//       back as POV-Ray holds it (single precision): its vertices' distance to the exact surface, its
//       normals' angle to the exact ones, and the rounding of both against the mesh in memory; JSON.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "mesh_fields.hpp"
#include "povstream/mesh/marching_cubes.hpp"

namespace {

using namespace povstream;

struct Errors {
  double max_vertex = 0, rms_vertex = 0, area = 0, volume = 0;
};

Errors measure(const mesh::Mesh& m, const double c[3], double r) {
  Errors e;
  for (const auto& p : m.vertices) {
    const double d =
        std::sqrt(std::pow(p[0] - c[0], 2) + std::pow(p[1] - c[1], 2) + std::pow(p[2] - c[2], 2)) - r;
    e.max_vertex = std::max(e.max_vertex, std::abs(d));
    e.rms_vertex += d * d;
  }
  e.rms_vertex = std::sqrt(e.rms_vertex / m.vertices.size());
  for (const auto& t : m.triangles) {
    const auto &a = m.vertices[t[0]], &b = m.vertices[t[1]], &q = m.vertices[t[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]},
                 w[3] = {q[0] - a[0], q[1] - a[1], q[2] - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    e.area += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    e.volume += (a[0] * (b[1] * q[2] - b[2] * q[1]) - a[1] * (b[0] * q[2] - b[2] * q[0]) +
                 a[2] * (b[0] * q[1] - b[1] * q[0])) /
                6;
  }
  return e;
}

double angle(const float n[3], const double p[3], const double c[3]) {
  const double d[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
  const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  const double ln = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
  const double dot = (n[0] * d[0] + n[1] * d[1] + n[2] * d[2]) / len / ln;
  return std::acos(std::max(-1.0, std::min(1.0, dot))) * 180 / M_PI;
}

struct Angles {
  double rms = 0, max = 0;
};

// Angular error of normals (one per vertex) against the sphere's.
Angles angles(const mesh::Mesh& m, const std::vector<std::array<float, 3>>& normals, const double c[3]) {
  Angles a;
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const double e = angle(normals[i].data(), m.vertices[i].data(), c);
    a.rms += e * e;
    a.max = std::max(a.max, e);
  }
  a.rms = std::sqrt(a.rms / m.vertices.size());
  return a;
}

// Central differences at an edge's two samples, interpolated along it as the mesher interpolates its own.
std::vector<std::array<float, 3>> central_normals(const mesh::Mesh& m, const std::vector<double>& v, int n) {
  auto value = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= n || y >= n || z >= n) return 0.0;
    return v[x + n * (y + n * std::size_t(z))];
  };
  std::vector<std::array<float, 3>> out(m.vertices.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    int a[3], axis = 0;
    double t = 0;
    for (int k = 0; k < 3; ++k) {
      const double s = m.vertices[i][k] - 0.5;
      a[k] = int(std::floor(s));
      if (s != a[k]) axis = k, t = s - a[k];
    }
    double g[3] = {0, 0, 0};
    for (int e = 0; e < 2; ++e) {
      int q[3] = {a[0], a[1], a[2]};
      q[axis] += e;
      const double w = e ? t : 1 - t;
      g[0] += w * (value(q[0] + 1, q[1], q[2]) - value(q[0] - 1, q[1], q[2]));
      g[1] += w * (value(q[0], q[1] + 1, q[2]) - value(q[0], q[1] - 1, q[2]));
      g[2] += w * (value(q[0], q[1], q[2] + 1) - value(q[0], q[1], q[2] - 1));
    }
    out[i] = {float(-g[0]), float(-g[1]), float(-g[2])};
  }
  return out;
}

// An exact implicit surface, inside positive, iso 0, in cell coordinates (sample i centred at i + 0.5).
struct Exact {
  bool sphere = true;
  double c[3] = {0, 0, 0}, r = 0;  // sphere
  double k = 0;                    // gyroid: sin(kx)cos(ky) + sin(ky)cos(kz) + sin(kz)cos(kx)

  double value(const double p[3], double g[3], double h[3][3]) const {
    if (sphere) {
      const double d[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      for (int i = 0; i < 3; ++i) {
        g[i] = -d[i] / len;
        for (int j = 0; j < 3; ++j) h[i][j] = -((i == j) - d[i] * d[j] / (len * len)) / len;
      }
      return r - len;
    }
    const double a = k * p[0], b = k * p[1], cc = k * p[2];
    const double sa = std::sin(a), ca = std::cos(a), sb = std::sin(b), cb = std::cos(b), sc = std::sin(cc),
                 co = std::cos(cc);
    const double t1 = sa * cb, t2 = sb * co, t3 = sc * ca, k2 = k * k;
    g[0] = k * (ca * cb - sc * sa);
    g[1] = k * (-sa * sb + cb * co);
    g[2] = k * (-sb * sc + co * ca);
    h[0][0] = -k2 * (t1 + t3);
    h[1][1] = -k2 * (t1 + t2);
    h[2][2] = -k2 * (t2 + t3);
    h[0][1] = h[1][0] = -k2 * ca * sb;
    h[1][2] = h[2][1] = -k2 * cb * sc;
    h[0][2] = h[2][0] = -k2 * co * sa;
    return t1 + t2 + t3;
  }

  // The surface point reached from p along the gradient (Newton), its outward normal and the largest
  // absolute principal curvature there; returns the distance |p - q|.
  double project(const double p[3], double n[3], double& kmax) const {
    double q[3] = {p[0], p[1], p[2]}, g[3], h[3][3];
    double f = 0;
    for (int it = 0; it < 4; ++it) {  // quadratic convergence from within a cell: 4 are plenty
      f = value(q, g, h);
      const double gg = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
      for (int i = 0; i < 3; ++i) q[i] -= f * g[i] / gg;
    }
    value(q, g, h);
    const double gl = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    for (int i = 0; i < 3; ++i) n[i] = -g[i] / gl;
    // Shape operator P H P / |g| (P the tangent projector): n is its null vector, the other two
    // eigenvalues the principal curvatures, from its trace and the sum of its principal 2x2 minors.
    double P[3][3], S[3][3], T[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) P[i][j] = (i == j) - n[i] * n[j];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        T[i][j] = 0;
        for (int l = 0; l < 3; ++l) T[i][j] += h[i][l] * P[l][j];
      }
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        S[i][j] = 0;
        for (int l = 0; l < 3; ++l) S[i][j] += P[i][l] * T[l][j] / gl;
      }
    const double tr = S[0][0] + S[1][1] + S[2][2];
    const double m2 = S[0][0] * S[1][1] - S[0][1] * S[1][0] + S[1][1] * S[2][2] - S[1][2] * S[2][1] +
                      S[0][0] * S[2][2] - S[0][2] * S[2][0];
    const double disc = std::sqrt(std::max(0.0, tr * tr - 4 * m2));
    kmax = std::max(std::abs(0.5 * (tr + disc)), std::abs(0.5 * (tr - disc)));
    return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
  }
};

double angle_deg(const double a[3], const double b[3]) {
  const double la = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  const double lb = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
  const double dot = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (la * lb);
  // atan2 of the cross and dot products: accurate for tiny angles (acos is not).
  const double x[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  const double cross = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) / (la * lb);
  return std::atan2(cross, dot) * 180 / M_PI;
}

// A vertex whose edge's samples have a gradient stencil (3x3x3) reaching beyond the box: its normal is the
// mesher's one-sided guess there, not a measure of the gradient's accuracy; left out of normal errors.
template <class P>
bool near_face(const P& p, int n) {
  for (int k = 0; k < 3; ++k)
    if (p[k] < 1.5 || p[k] > n - 1.5) return true;
  return false;
}

struct Stat {
  double max = 0, sum2 = 0;
  std::size_t n = 0;
  void add(double e) { max = std::max(max, std::abs(e)), sum2 += e * e, ++n; }
  double rms() const { return n ? std::sqrt(sum2 / n) : 0; }
};

std::vector<int> parse_sizes(const std::string& s) {
  std::vector<int> out;
  std::size_t i = 0;
  while (i < s.size()) {
    std::size_t j = s.find(',', i);
    if (j == std::string::npos) j = s.size();
    out.push_back(std::stoi(s.substr(i, j - i)));
    i = j + 1;
  }
  return out;
}

Exact exact_of(const std::string& field, int n, bool convergence) {
  Exact e;
  if (field == "sphere") {
    e.sphere = true;
    const double off = convergence ? 1 : 0;  // the convergence sphere's centre is off the grid
    e.c[0] = 0.5 * n + 0.13 * off, e.c[1] = 0.5 * n - 0.21 * off, e.c[2] = 0.5 * n + 0.05 * off;
    e.r = 0.4 * n;
  } else if (field == "gyroid") {
    e.sphere = false;
    e.k = 2 * M_PI * (convergence ? 2.0 : n / 32.0) / n;  // bench::gyroid(n, n / 32) for the raw volumes
  } else {
    throw std::invalid_argument("field must be sphere or gyroid, got '" + field + "'");
  }
  return e;
}

std::vector<float> sample(const Exact& e, int n) {
  std::vector<float> v(std::size_t(n) * n * n);
  std::size_t i = 0;
  double g[3], h[3][3];
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double p[3] = {x + 0.5, y + 0.5, z + 0.5};
        v[i++] = float(e.value(p, g, h));
      }
  return v;
}

int convergence(const std::vector<int>& sizes) {
  for (const char* field : {"sphere", "gyroid"})
    for (int n : sizes) {
      const Exact e = exact_of(field, n, true);
      const auto v = sample(e, n);
      mesh::VolumeView<float> view{v.data(), {n, n, n}, {1, 1, 1}};
      mesh::ExtractOptions o;
      o.iso = 0;
      o.outside_is_gas = false;  // the gyroid leaves the box: no caps along its faces (they are no surface)
      const auto m = mesh::extract(view, o);
      Stat dist, ang;
      double kmax = 0;
      for (std::size_t i = 0; i < m.vertices.size(); ++i) {
        double nrm[3], k;
        dist.add(e.project(m.vertices[i].data(), nrm, k));
        kmax = std::max(kmax, k);
        const double got[3] = {m.normals[i][0], m.normals[i][1], m.normals[i][2]};
        if (!near_face(m.vertices[i], n)) ang.add(angle_deg(got, nrm));
      }
      std::printf(
          "{\"field\": \"%s\", \"n\": %d, \"vertices\": %zu, \"triangles\": %zu, \"max_dist\": %.6g, "
          "\"rms_dist\": %.6g, \"bound\": %.6g, \"min_radius\": %.6g, \"max_normal_deg\": %.6g, "
          "\"rms_normal_deg\": %.6g}\n",
          field, n, m.vertices.size(), m.triangles.size(), dist.max, dist.rms(), kmax / 8, 1 / kmax, ang.max,
          ang.rms());
      std::fflush(stdout);
    }
  return 0;
}

// The floats of each <x, y, z> of a mesh2 list ("vertex_vectors" or "normal_vectors"), as POV-Ray holds
// them, back in the solver's (x, y, z).
std::vector<std::array<float, 3>> read_list(const std::string& text, const char* list) {
  std::vector<std::array<float, 3>> out;
  const auto at = text.find(list);
  if (at == std::string::npos) return out;
  const char* p = text.c_str() + text.find('{', at) + 1;
  char* end;
  const long count = std::strtol(p, &end, 10);
  p = end;
  out.reserve(std::size_t(std::max(0L, count)));
  for (long i = 0; i < count; ++i) {
    p = std::strchr(p, '<');
    if (!p) throw std::runtime_error(std::string(list) + ": " + std::to_string(i) + " of " + std::to_string(count) + " vectors");
    double c[3];
    ++p;
    for (double& x : c) {
      x = std::strtod(p, &end);
      p = end + 1;  // past ',' or '>'
    }
    out.push_back({float(c[0]), float(c[2]), float(c[1])});  // POV-Ray <x, z, y> -> solver
  }
  return out;
}

int inc_errors(const std::string& path, const std::string& field, int n) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error(path + ": cannot open");
  std::string text;
  char buf[1 << 16];
  for (std::size_t got; (got = std::fread(buf, 1, sizeof buf, f)) > 0;) text.append(buf, got);
  std::fclose(f);
  const auto verts = read_list(text, "vertex_vectors");
  const auto norms = read_list(text, "normal_vectors");
  const Exact e = exact_of(field, n, false);
  // The reference: the same volume bench_mesh --raw writes, meshed in memory (double vertices).
  const auto v = field == "sphere" ? bench::sphere_sdf(n, 0.4 * n) : bench::gyroid(n, n / 32.0);
  mesh::VolumeView<float> view{v.data(), {n, n, n}, {1, 1, 1}};
  mesh::ExtractOptions o;
  o.iso = 0;
  const auto m = mesh::extract(view, o);
  const bool same = verts.size() == m.vertices.size();  // povstream's own output: vertex i is vertex i
  // povstream mesh closes the surface along the box's faces (its outside is gas): those caps' vertices lie
  // between the last samples and the gas layer, not on the exact surface, and are left out.
  auto on_cap = [n](const auto& p) {
    for (int k = 0; k < 3; ++k)
      if (p[k] < 0.5 || p[k] > n - 0.5) return true;
    return false;
  };
  Stat dist, ang, mdist, mang, round, round_ang;
  std::size_t caps = 0;
  for (std::size_t i = 0; i < verts.size(); ++i) {
    if (on_cap(verts[i])) {
      ++caps;
      continue;
    }
    const double p[3] = {verts[i][0], verts[i][1], verts[i][2]};
    double nrm[3], k;
    dist.add(e.project(p, nrm, k));
    if (i < norms.size() && !near_face(verts[i], n)) {
      const double got[3] = {norms[i][0], norms[i][1], norms[i][2]};
      ang.add(angle_deg(got, nrm));
    }
  }
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    if (on_cap(m.vertices[i])) continue;
    double nrm[3], k;
    mdist.add(e.project(m.vertices[i].data(), nrm, k));
    const double got[3] = {m.normals[i][0], m.normals[i][1], m.normals[i][2]};
    if (!near_face(m.vertices[i], n)) mang.add(angle_deg(got, nrm));
    if (same) {
      const auto& q = m.vertices[i];
      round.add(std::sqrt(std::pow(verts[i][0] - q[0], 2) + std::pow(verts[i][1] - q[1], 2) +
                          std::pow(verts[i][2] - q[2], 2)));
      if (i < norms.size()) {
        const double a[3] = {norms[i][0], norms[i][1], norms[i][2]};
        round_ang.add(angle_deg(a, got));
      }
    }
  }
  std::printf(
      "{\"file\": \"%s\", \"field\": \"%s\", \"n\": %d, \"vertices\": %zu, \"normals\": %zu, "
      "\"same_vertices\": %s, \"cap_vertices\": %zu, \"max_dist\": %.6g, \"rms_dist\": %.6g, \"max_normal_deg\": %.6g, "
      "\"rms_normal_deg\": %.6g, \"mesh_max_dist\": %.6g, \"mesh_rms_dist\": %.6g, "
      "\"mesh_max_normal_deg\": %.6g, \"mesh_rms_normal_deg\": %.6g, \"round_max\": %.6g, "
      "\"round_rms\": %.6g, \"round_max_normal_deg\": %.6g, \"round_rms_normal_deg\": %.6g}\n",
      path.c_str(), field.c_str(), n, verts.size(), norms.size(), same ? "true" : "false", caps, dist.max, dist.rms(),
      ang.max, ang.rms(), mdist.max, mdist.rms(), mang.max, mang.rms(), round.max, round.rms(), round_ang.max,
      round_ang.rms());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int sub = 16;
  std::string conv, inc, field = "sphere";
  int n = 256;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sub" && i + 1 < argc)
      sub = std::max(1, std::atoi(argv[++i]));
    else if (a == "--convergence" && i + 1 < argc)
      conv = argv[++i];
    else if (a == "--inc" && i + 1 < argc)
      inc = argv[++i];
    else if (a == "--field" && i + 1 < argc)
      field = argv[++i];
    else if (a == "--n" && i + 1 < argc)
      n = std::max(2, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr,
                   "usage: bench_mesh_accuracy [--sub 16] | --convergence 16,32,64 | --inc FILE --field "
                   "sphere|gyroid --n N\n");
      return 2;
    }
  }
  try {
    if (!conv.empty()) return convergence(parse_sizes(conv));
    if (!inc.empty()) return inc_errors(inc, field, n);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_mesh_accuracy: %s\n", e.what());
    return 1;
  }
  std::printf("Sphere from its exact signed distance (iso 0), centre off the grid; h = 1 cell:\n\n");
  std::printf(
      "| R | volume | max vertex error | bound h²/8R | RMS vertex error | area error | volume error |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (double r : {8.0, 16.0, 32.0, 64.0}) {
    const int n = int(2 * r) + 8;
    const double c[3] = {n / 2.0 + 0.13, n / 2.0 - 0.21, n / 2.0 + 0.05};
    std::vector<double> v(std::size_t(n) * n * n);
    std::size_t i = 0;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
          v[i++] = r - std::sqrt(std::pow(x + 0.5 - c[0], 2) + std::pow(y + 0.5 - c[1], 2) +
                                 std::pow(z + 0.5 - c[2], 2));
    mesh::VolumeView<double> view{v.data(), {n, n, n}, {1, 1, 1}};
    mesh::ExtractOptions o;
    o.iso = 0;
    o.normals = mesh::NormalSource::None;
    const auto m = mesh::extract(view, o);
    const auto e = measure(m, c, r);
    std::printf("| %g | %d³ | %.5f | %.5f | %.5f | %+.3f %% | %+.3f %% |\n", r, n, e.max_vertex, 1 / (8 * r),
                e.rms_vertex, 100 * (e.area / (4 * M_PI * r * r) - 1),
                100 * (e.volume / (4 / 3.0 * M_PI * r * r * r) - 1));
    std::fflush(stdout);
  }
  std::printf(
      "\nSphere as fill levels (volume fractions from %d³ samples per cut cell, iso 0.5), centre off the "
      "grid;\n"
      "normal errors are angles to the exact normal at the vertex (degrees):\n\n",
      sub);
  std::printf(
      "| R | max vertex error | RMS vertex error | Sobel RMS | Sobel max | central differences RMS | central "
      "differences max | given exact normals RMS | area error | volume error |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (double r : {4.0, 8.0, 16.0, 32.0}) {
    const int n = int(2 * r) + 8;
    const double c[3] = {n / 2.0 + 0.13, n / 2.0 - 0.21, n / 2.0 + 0.05};
    const auto v = bench::sphere_fill(n, c, r, sub);
    mesh::VolumeView<double> view{v.data(), {n, n, n}, {1, 1, 1}};
    const auto m = mesh::extract(view, {});
    const auto e = measure(m, c, r);
    const auto sobel = angles(m, m.normals, c);
    const auto central = angles(m, central_normals(m, v, n), c);
    std::vector<float> exact(3 * v.size());
    std::size_t i = 0;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x, ++i) {
          const double d[3] = {x + 0.5 - c[0], y + 0.5 - c[1], z + 0.5 - c[2]};
          const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
          for (int k = 0; k < 3; ++k) exact[3 * i + k] = float(d[k] / len);
        }
    mesh::ExtractOptions given;
    given.normals = mesh::NormalSource::Given;
    given.given_normals = exact.data();
    const auto g = mesh::extract(view, given);
    std::printf("| %g | %.4f | %.4f | %.2f | %.2f | %.2f | %.2f | %.3f | %+.3f %% | %+.3f %% |\n", r,
                e.max_vertex, e.rms_vertex, sobel.rms, sobel.max, central.rms, central.max,
                angles(g, g.normals, c).rms, 100 * (e.area / (4 * M_PI * r * r) - 1),
                100 * (e.volume / (4 / 3.0 * M_PI * r * r * r) - 1));
    std::fflush(stdout);
  }
  return 0;
}
