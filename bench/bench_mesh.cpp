// Marching cubes throughput: povstream::mesh::extract against VTK's vtkFlyingEdges3D (when built with
// VTK) on the same float32 volumes, both with vertex normals; and the zero-area triangles each emits on
// values exactly at the threshold. Prints markdown tables (docs/BENCHMARKS.md, section "Meshing").
//   bench_mesh [--sizes 128,256] [--reps 3] [--threads 2] [--field sphere|gyroid] [--raw FILE] [--json]
//   bench_mesh --vtk-inc IN.raw OUT.inc --sizes N [--threads 1]
// --json: one JSON object per mesher, size and field (every timed run), for bench/report/measures/mesh.py.
// --vtk-inc: the whole process a VTK user runs (raw float32 N^3 in, vtkFlyingEdges3D, a %g mesh2 out),
// to time as a process against `povstream mesh`.
// Times are of the whole extraction (ours: into a povstream::mesh::Mesh; VTK: Update() into a
// vtkPolyData): the best and the median wall time of --reps runs after one untimed run, the meshers taking
// turns; and the process CPU time, which a loaded machine disturbs less than the wall time.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <sstream>
#include <stdexcept>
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

double cpu_now() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

struct Row {
  std::string field, tool;
  int n = 0, threads = 1;
  std::vector<double> wall, cpu;
  std::size_t vertices = 0, triangles = 0;
};

void print_json(const Row& r) {
  std::printf("{\"field\": \"%s\", \"mesher\": \"%s\", \"n\": %d, \"threads\": %d, \"triangles\": %zu, "
              "\"vertices\": %zu, \"wall\": [",
              r.field.c_str(), r.tool.c_str(), r.n, r.threads, r.triangles, r.vertices);
  for (std::size_t i = 0; i < r.wall.size(); ++i) std::printf("%s%.6g", i ? ", " : "", r.wall[i]);
  std::printf("], \"cpu\": [");
  for (std::size_t i = 0; i < r.cpu.size(); ++i) std::printf("%s%.6g", i ? ", " : "", r.cpu[i]);
  std::printf("]}\n");
  std::fflush(stdout);
}

void print(const Row& r) {
  const double voxels = double(r.n) * r.n * r.n;
  const double best = *std::min_element(r.wall.begin(), r.wall.end());
  std::printf("| %s | %d³ | %s | %d | %.1f | %.1f | %.1f | %.0f | %.2f | %zu | %zu |\n", r.field.c_str(), r.n,
              r.tool.c_str(), r.threads, best * 1e3, median(r.wall) * 1e3,
              *std::min_element(r.cpu.begin(), r.cpu.end()) * 1e3, voxels / best / 1e6,
              double(r.triangles) / best / 1e6, r.triangles, r.vertices);
  std::fflush(stdout);
}

void ours(Row& r, const std::vector<float>& v, double iso, bool timed) {
  mesh::VolumeView<float> view;
  view.values = v.data();
  view.dims = {r.n, r.n, r.n};
  mesh::ExtractOptions o;
  o.iso = iso;
  o.threads = r.threads;
  const double c0 = cpu_now();
  const auto t0 = std::chrono::steady_clock::now();
  const auto m = mesh::extract(view, o);
  const auto t1 = std::chrono::steady_clock::now();
  const double c1 = cpu_now();
  if (timed) r.wall.push_back(std::chrono::duration<double>(t1 - t0).count()), r.cpu.push_back(c1 - c0);
  r.vertices = m.vertices.size();
  r.triangles = m.triangles.size();
}

#ifdef POVSTREAM_HAVE_VTK
void vtk(Row& r, const std::vector<float>& v, double iso, bool timed) {
  const double c0 = cpu_now();
  const auto res = bench::vtk_flying_edges(v.data(), {r.n, r.n, r.n}, iso, true, r.threads);
  const double c1 = cpu_now();
  if (timed) r.wall.push_back(res.seconds), r.cpu.push_back(c1 - c0);
  r.vertices = res.vertices;
  r.triangles = res.triangles;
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
  std::string only;  // --field sphere|gyroid: one field only
  std::string raw;   // --raw FILE: write the field (of the first size) as raw float32 and stop
  std::string vtk_in, vtk_out;  // --vtk-inc IN OUT
  bool json = false;
  bool threads_given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sizes" && i + 1 < argc)
      sizes = parse_list(argv[++i]);
    else if (a == "--reps" && i + 1 < argc)
      reps = std::max(1, std::atoi(argv[++i]));
    else if (a == "--raw" && i + 1 < argc)
      raw = argv[++i];
    else if (a == "--field" && i + 1 < argc)
      only = argv[++i];
    else if (a == "--threads" && i + 1 < argc)
      threads = std::max(1, std::atoi(argv[++i])), threads_given = true;
    else if (a == "--json")
      json = true;
    else if (a == "--vtk-inc" && i + 2 < argc)
      vtk_in = argv[++i], vtk_out = argv[++i];
    else {
      std::fprintf(stderr,
                   "usage: bench_mesh [--sizes 128,256] [--reps 3] [--threads 2] [--field sphere|gyroid] [--raw FILE] "
                   "[--json]\n       bench_mesh --vtk-inc IN.raw OUT.inc --sizes N [--threads 1]\n");
      return 2;
    }
  }
  if (!raw.empty()) {  // for `povstream mesh` and POV-Ray's parse of its output
    const int n = sizes.at(0);
    const auto v = only == "gyroid" ? bench::gyroid(n, n / 32.0) : bench::sphere_sdf(n, 0.4 * n);
    FILE* f = std::fopen(raw.c_str(), "wb");
    if (!f || std::fwrite(v.data(), sizeof(float), v.size(), f) != v.size() || std::fclose(f) != 0) {
      std::fprintf(stderr, "bench_mesh: cannot write %s\n", raw.c_str());
      return 1;
    }
    return 0;
  }
  if (!vtk_in.empty()) {
#ifdef POVSTREAM_HAVE_VTK
    const int n = sizes.at(0);
    std::vector<float> v(std::size_t(n) * n * n);
    FILE* f = std::fopen(vtk_in.c_str(), "rb");
    if (!f || std::fread(v.data(), sizeof(float), v.size(), f) != v.size()) {
      std::fprintf(stderr, "bench_mesh: %s: cannot read %d^3 float32 values\n", vtk_in.c_str(), n);
      return 1;
    }
    std::fclose(f);
    try {
      const auto r = bench::vtk_mesh2_file(v.data(), {n, n, n}, 0.0, threads_given ? threads : 1, vtk_out.c_str());
      std::printf("%s: %zu vertices, %zu triangles (VTK %s vtkFlyingEdges3D, %%g writer)\n", vtk_out.c_str(),
                  r.vertices, r.triangles, bench::vtk_version());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_mesh: %s\n", e.what());
      return 1;
    }
    return 0;
#else
    std::fprintf(stderr, "bench_mesh: --vtk-inc: built without VTK (install libvtk9-dev and reconfigure)\n");
    return 1;
#endif
  }
  if (json) {
#ifndef POVSTREAM_HAVE_VTK
    std::fprintf(stderr, "bench_mesh: note: built without VTK: no vtkFlyingEdges3D rows\n");
#endif
  } else {
#ifdef POVSTREAM_HAVE_VTK
  std::printf("Reference: VTK %s vtkFlyingEdges3D, ComputeNormals on.\n\n", bench::vtk_version());
#else
  std::printf("Reference: none (built without VTK: install libvtk9-dev and reconfigure).\n\n");
#endif
  std::printf(
      "| field | volume | mesher | threads | best ms | median ms | CPU ms (best) | Mvoxel/s | Mtriangles/s | "
      "triangles | vertices |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  }
  for (int n : sizes) {
    const struct {
      const char* name;
      std::vector<float> values;
    } fields[] = {{"sphere SDF", bench::sphere_sdf(n, 0.4 * n)}, {"gyroid", bench::gyroid(n, n / 32.0)}};
    for (const auto& f : fields) {
      if (!only.empty() && std::string(f.name).find(only) == std::string::npos) continue;
      // The meshers take turns, so a change in the machine's load hits all of them alike.
      std::vector<Row> rows;
      for (int t : threads > 1 ? std::vector<int>{1, threads} : std::vector<int>{1}) {
        rows.push_back(Row{f.name, "povstream::mesh", n, t, {}, {}});
#ifdef POVSTREAM_HAVE_VTK
        rows.push_back(Row{f.name, "vtkFlyingEdges3D", n, t, {}, {}});
#endif
      }
      for (int rep = 0; rep <= reps; ++rep)
        for (auto& r : rows) {
#ifdef POVSTREAM_HAVE_VTK
          if (r.tool != "povstream::mesh") {
            vtk(r, f.values, 0.0, rep > 0);
            continue;
          }
#endif
          ours(r, f.values, 0.0, rep > 0);
        }
      for (const auto& r : rows) json ? print_json(r) : print(r);
    }
  }
  if (json) return 0;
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
