// Accuracy of povstream::mesh::extract against analytic spheres, printed as markdown tables
// (docs/BENCHMARKS.md, section "Meshing"):
//   1. a sphere from its exact signed distance: vertex error against the bound of linear interpolation
//      (h^2 / 8R), area and enclosed volume;
//   2. a sphere given as fill levels (volume fractions): vertex and normal errors at several radii, the
//      3x3x3 Sobel gradient against central differences and against the exact normals given per sample.
//   bench_mesh_accuracy [--sub 16]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

}  // namespace

int main(int argc, char** argv) {
  int sub = 16;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--sub" && i + 1 < argc)
      sub = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: bench_mesh_accuracy [--sub 16]\n");
      return 2;
    }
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
