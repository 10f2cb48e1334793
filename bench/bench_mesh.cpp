// Marching cubes throughput: povstream::mesh::extract against VTK's vtkFlyingEdges3D (when built with
// VTK) on the same float32 volumes, both with vertex normals; and the zero-area triangles each emits on
// values exactly at the threshold. Prints markdown tables (docs/BENCHMARKS.md, section "Meshing").
//   bench_mesh [--sizes 128,256] [--reps 3] [--threads 2]
// Each time is the median of --reps runs of the whole extraction (ours: into povstream::mesh::Mesh; VTK:
// Update() into a vtkPolyData), after one untimed run.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "mesh_fields.hpp"
#include "povstream/mesh/marching_cubes.hpp"
#ifdef POVSTREAM_HAVE_VTK
#include "mesh_vtk.hpp"
#endif

namespace {

using namespace povstream;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::size_t zero_area(const mesh::Mesh& m) {
  std::size_t n = 0;
  for (const auto& t : m.triangles) {
    const auto &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const double u[3] = {float(b[0]) - float(a[0]), float(b[1]) - float(a[1]), float(b[2]) - float(a[2])};
    const double w[3] = {float(c[0]) - float(a[0]), float(c[1]) - float(a[1]), float(c[2]) - float(a[2])};
    const double x = u[1] * w[2] - u[2] * w[1], y = u[2] * w[0] - u[0] * w[2], z = u[0] * w[1] - u[1] * w[0];
    n += !(x * x + y * y + z * z > 0);
  }
  return n;
}

struct Row {
  std::string field, tool;
  int n = 0, threads = 1;
  double seconds = 0;
  std::size_t vertices = 0, triangles = 0;
};

void print(const Row& r) {
  const double voxels = double(r.n) * r.n * r.n;
  std::printf("| %s | %d³ | %s | %d | %.1f | %.0f | %.2f | %zu | %zu |\n", r.field.c_str(), r.n,
              r.tool.c_str(), r.threads, r.seconds * 1e3, voxels / r.seconds / 1e6,
              double(r.triangles) / r.seconds / 1e6, r.triangles, r.vertices);
  std::fflush(stdout);
}

Row ours(const std::string& field, const std::vector<float>& v, int n, double iso, int threads, int reps) {
  mesh::VolumeView<float> view;
  view.values = v.data();
  view.dims = {n, n, n};
  mesh::ExtractOptions o;
  o.iso = iso;
  o.threads = threads;
  Row r{field, "povstream::mesh", n, threads};
  std::vector<double> t;
  for (int i = 0; i <= reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto m = mesh::extract(view, o);
    const auto t1 = std::chrono::steady_clock::now();
    if (i) t.push_back(std::chrono::duration<double>(t1 - t0).count());
    r.vertices = m.vertices.size();
    r.triangles = m.triangles.size();
  }
  r.seconds = median(t);
  return r;
}

#ifdef POVSTREAM_HAVE_VTK
Row vtk(const std::string& field, const std::vector<float>& v, int n, double iso, int threads, int reps) {
  Row r{field, "vtkFlyingEdges3D", n, threads};
  std::vector<double> t;
  for (int i = 0; i <= reps; ++i) {
    const auto res = bench::vtk_flying_edges(v.data(), {n, n, n}, iso, true, threads);
    if (i) t.push_back(res.seconds);
    r.vertices = res.vertices;
    r.triangles = res.triangles;
  }
  r.seconds = median(t);
  return r;
}
#endif

std::vector<int> parse_list(const char* s) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string part;
  while (std::getline(ss, part, ',')) out.push_back(std::stoi(part));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes{128, 256};
  int reps = 3, threads = 2;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sizes" && i + 1 < argc)
      sizes = parse_list(argv[++i]);
    else if (a == "--reps" && i + 1 < argc)
      reps = std::max(1, std::atoi(argv[++i]));
    else if (a == "--threads" && i + 1 < argc)
      threads = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: bench_mesh [--sizes 128,256] [--reps 3] [--threads 2]\n");
      return 2;
    }
  }
#ifdef POVSTREAM_HAVE_VTK
  std::printf("Reference: VTK %s vtkFlyingEdges3D, ComputeNormals on.\n\n", bench::vtk_version());
#else
  std::printf("Reference: none (built without VTK: install libvtk9-dev and reconfigure).\n\n");
#endif
  std::printf(
      "| field | volume | mesher | threads | ms | Mvoxel/s | Mtriangles/s | triangles | vertices |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (int n : sizes) {
    const struct {
      const char* name;
      std::vector<float> values;
    } fields[] = {{"sphere SDF", bench::sphere_sdf(n, 0.4 * n)}, {"gyroid", bench::gyroid(n, n / 32.0)}};
    for (const auto& f : fields) {
      print(ours(f.name, f.values, n, 0.0, 1, reps));
      if (threads > 1) print(ours(f.name, f.values, n, 0.0, threads, reps));
#ifdef POVSTREAM_HAVE_VTK
      print(vtk(f.name, f.values, n, 0.0, 1, reps));
      if (threads > 1) print(vtk(f.name, f.values, n, 0.0, threads, reps));
#endif
    }
  }
  // Values exactly at the threshold.
  const int n = 64;
  const auto ball = bench::exact_iso_ball(n, 20);
  mesh::VolumeView<float> view;
  view.values = ball.data();
  view.dims = {n, n, n};
  const auto m = mesh::extract(view, {});
  std::printf(
      "\nValues exactly at the threshold (64³: 1 inside r = 20, 0.5 on a one-cell shell, 0 outside; iso "
      "0.5):\n\n");
  std::printf("| mesher | triangles | zero-area triangles |\n|---|---|---|\n");
  std::printf("| povstream::mesh | %zu | %zu |\n", m.triangles.size(), zero_area(m));
#ifdef POVSTREAM_HAVE_VTK
  const auto r = bench::vtk_flying_edges(ball.data(), {n, n, n}, 0.5, true, 1);
  std::printf("| vtkFlyingEdges3D | %zu | %zu |\n", r.triangles, r.zero_area);
#endif
  return 0;
}
