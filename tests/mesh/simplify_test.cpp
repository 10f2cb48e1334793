// simplify(): the result is closed, manifold and outward-oriented, and its distance to the marching-cubes
// mesh, measured both ways by brute force, is within the bound; a zero bound changes nothing; and
// `povstream mesh --simplify` writes the library's simplified mesh.
#include "povstream/mesh/simplify.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "check.hpp"
#include "fields.hpp"

namespace povstream::mesh {
namespace {

using test::check;
using test::view;
using Vec = std::array<double, 3>;

Vec sub(const Vec& a, const Vec& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(const Vec& a, const Vec& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// Distance from p to triangle abc, independently of the library: the least of the distance to the plane
// (when the foot is inside) and to the three edges.
double point_triangle(const Vec& p, const Vec& a, const Vec& b, const Vec& c) {
  auto segment = [&](const Vec& u, const Vec& v) {
    const Vec d = sub(v, u);
    const double t = std::clamp(dot(sub(p, u), d) / dot(d, d), 0.0, 1.0);
    const Vec q{u[0] + t * d[0] - p[0], u[1] + t * d[1] - p[1], u[2] + t * d[2] - p[2]};
    return std::sqrt(dot(q, q));
  };
  double best = std::min({segment(a, b), segment(b, c), segment(c, a)});
  const Vec e1 = sub(b, a), e2 = sub(c, a);
  const Vec n{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  const double nn = dot(n, n);
  if (nn > 0) {
    const double h = dot(sub(p, a), n) / nn;
    const Vec f{p[0] - h * n[0], p[1] - h * n[1], p[2] - h * n[2]};
    // Barycentric coordinates of the foot.
    const Vec w = sub(f, a);
    const double d00 = dot(e1, e1), d01 = dot(e1, e2), d11 = dot(e2, e2), d20 = dot(w, e1), d21 = dot(w, e2);
    const double den = d00 * d11 - d01 * d01;
    const double v = (d11 * d20 - d01 * d21) / den, u = (d00 * d21 - d01 * d20) / den;
    if (v >= 0 && u >= 0 && u + v <= 1) best = std::min(best, std::abs(h) * std::sqrt(nn));
  }
  return best;
}

// Every triangle, skipping those whose bounding box is already farther than the best so far.
double point_mesh(const Vec& p, const Mesh& m) {
  double best = INFINITY;
  for (const auto& t : m.triangles) {
    const Vec &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    double box2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double lo = std::min({a[k], b[k], c[k]}), hi = std::max({a[k], b[k], c[k]});
      const double d = p[k] < lo ? lo - p[k] : p[k] > hi ? p[k] - hi : 0;
      box2 += d * d;
    }
    if (box2 >= best * best) continue;
    best = std::min(best, point_triangle(p, a, b, c));
  }
  return best;
}

struct TwoWay {
  double input_to_output = 0;  // the farthest input vertex from the simplified surface
  double output_to_input = 0;  // the farthest sampled point of the simplified surface from the input
};

// Brute force: every input vertex against every output triangle; points of each output triangle on a
// barycentric grid (corners, edges and inside) against every input triangle.
TwoWay measure(const Mesh& in, const Mesh& out, int grid = 4) {
  TwoWay r;
  for (const auto& v : in.vertices) r.input_to_output = std::max(r.input_to_output, point_mesh(v, out));
  for (const auto& t : out.triangles)
    for (int i = 0; i <= grid; ++i)
      for (int j = 0; i + j <= grid; ++j) {
        const double u = double(i) / grid, v = double(j) / grid, w = 1 - u - v;
        const Vec &a = out.vertices[t[0]], &b = out.vertices[t[1]], &c = out.vertices[t[2]];
        const Vec p{w * a[0] + u * b[0] + v * c[0], w * a[1] + u * b[1] + v * c[1], w * a[2] + u * b[2] + v * c[2]};
        r.output_to_input = std::max(r.output_to_input, point_mesh(p, in));
      }
  return r;
}

// A gyroid sheet: sin x cos y + sin y cos z + sin z cos x = 0, `period` cells per period.
std::vector<double> gyroid(std::array<int, 3> n, double period) {
  std::vector<double> v(std::size_t(n[0]) * n[1] * n[2]);
  std::size_t i = 0;
  const double k = 2 * M_PI / period;
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x) {
        const double X = k * (x + 0.5), Y = k * (y + 0.5), Z = k * (z + 0.5);
        v[i++] = std::sin(X) * std::cos(Y) + std::sin(Y) * std::cos(Z) + std::sin(Z) * std::cos(X);
      }
  return v;
}

Mesh sphere_mesh() {
  const int n = 28;
  const auto v = test::sphere_distance({n, n, n}, {14.1, 13.8, 14.2}, 10.3, 0.0);
  ExtractOptions o;
  o.iso = 0;
  return extract(view(v, {n, n, n}), o);
}

Mesh gyroid_mesh() {
  const int n = 24;
  const auto v = gyroid({n, n, n}, 12.5);
  ExtractOptions o;
  o.iso = 0;
  return extract(view(v, {n, n, n}), o);
}

void expect_valid(const Mesh& in, const Mesh& out, double bound, const char* what) {
  const auto t = check(out);
  EXPECT_TRUE(t.closed()) << what << " bound " << bound << ": " << t.str();
  EXPECT_EQ(t.euler, check(in).euler) << what << " bound " << bound << ": the genus changed";
  EXPECT_GT(t.volume, 0) << what << ": not outward";
  ASSERT_EQ(out.normals.size(), out.vertices.size());
  for (const auto& n : out.normals)
    EXPECT_NEAR(std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]), 1.0, 1e-5);
  const TwoWay d = measure(in, out);
  EXPECT_LE(d.input_to_output, bound + 1e-9) << what;
  EXPECT_LE(d.output_to_input, bound + 1e-9) << what;
}

TEST(Simplify, SphereStaysClosedWithinTheBoundAndLosesMostTriangles) {
  const Mesh in = sphere_mesh();
  ASSERT_TRUE(check(in).closed());
  for (double bound : {0.05, 0.2, 0.5}) {
    SimplifyStats s;
    SimplifyOptions o;
    o.max_distance = bound;
    const Mesh out = simplify(in, o, &s);
    expect_valid(in, out, bound, "sphere");
    EXPECT_EQ(s.triangles_in, in.triangles.size());
    EXPECT_EQ(s.triangles_out, out.triangles.size());
    EXPECT_EQ(s.collapses * 2, in.triangles.size() - out.triangles.size());
    // A sphere of radius R meshed within d needs triangles of about sqrt(8 R d) across.
    if (bound >= 0.2) {
      EXPECT_LT(out.triangles.size() * 4, in.triangles.size()) << "bound " << bound;
    }
  }
}

TEST(Simplify, GyroidStaysClosedWithinTheBound) {
  const Mesh in = gyroid_mesh();
  ASSERT_TRUE(check(in).closed());
  // This gyroid bends within a few cells: the default normal angle keeps most of its triangles, so the
  // distance bound alone is tested with the normal rule off, and both together with it on.
  for (double angle : {180.0, 20.0}) {
    SimplifyOptions o;
    o.max_distance = 0.3;
    o.max_normal_angle = angle;
    SimplifyStats s;
    const Mesh out = simplify(in, o, &s);
    expect_valid(in, out, o.max_distance, angle == 180 ? "gyroid, any normals" : "gyroid");
    if (angle == 180) {
      EXPECT_LT(out.triangles.size() * 2, in.triangles.size());
      EXPECT_EQ(s.rejected_normal, 0u);
    } else {
      EXPECT_GT(s.rejected_normal, 0u);
      EXPECT_LT(out.triangles.size(), in.triangles.size());
    }
  }
}

TEST(Simplify, ZeroBoundChangesNothing) {
  const Mesh in = gyroid_mesh();
  const Mesh out = simplify(in, {});
  EXPECT_EQ(out.vertices, in.vertices);
  EXPECT_EQ(out.normals, in.normals);
  EXPECT_EQ(out.triangles, in.triangles);
}

TEST(Simplify, WithoutNormalsGivesNone) {
  const int n = 16;
  const auto v = test::sphere_distance({n, n, n}, {8.1, 7.9, 8.2}, 5.2, 0.0);
  ExtractOptions e;
  e.iso = 0;
  e.normals = NormalSource::None;
  const Mesh in = extract(view(v, {n, n, n}), e);
  SimplifyOptions o;
  o.max_distance = 0.2;
  const Mesh out = simplify(in, o);
  EXPECT_TRUE(out.normals.empty());
  EXPECT_TRUE(check(out).closed()) << check(out).str();
  EXPECT_LT(out.triangles.size(), in.triangles.size());
}

TEST(Simplify, RejectsABadBoundAndAnOpenMesh) {
  Mesh in = sphere_mesh();
  SimplifyOptions o;
  o.max_distance = -1;
  EXPECT_THROW(simplify(in, o), std::invalid_argument);
  o.max_distance = NAN;
  EXPECT_THROW(simplify(in, o), std::invalid_argument);
  o.max_distance = 0.1;
  in.triangles.pop_back();  // now open
  try {
    simplify(in, o);
    FAIL() << "an open mesh was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not closed and manifold"), std::string::npos) << e.what();
  }
}

TEST(Simplify, CommandLineWritesTheSimplifiedMesh) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("povstream_simplify_cli_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const int n = 28;
  const auto v = test::sphere_distance({n, n, n}, {14.1, 13.8, 14.2}, 10.3, 0.0);
  std::vector<float> f(v.begin(), v.end());
  std::ofstream(dir / "s.raw", std::ios::binary).write(reinterpret_cast<const char*>(f.data()), f.size() * 4);
  auto run = [&](const std::string& args) {
    const std::string cmd = "cd '" + dir.string() + "' && '" POVSTREAM_EXE "' mesh --in s.raw --dims 28,28,28 --iso 0 " +
                            args + " > out.txt 2>&1";
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  auto slurp = [&](const char* name) {
    std::ifstream in(dir / name, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  ASSERT_EQ(run("--simplify 0.25 --out s.inc"), 0) << slurp("out.txt");
  VolumeView<float> w;
  w.values = f.data();
  w.dims = {n, n, n};
  ExtractOptions e;
  e.iso = 0;
  SimplifyOptions o;
  o.max_distance = 0.25;
  EXPECT_EQ(slurp("s.inc"), mesh2_sdl(simplify(extract(w, e), o)));
  EXPECT_NE(slurp("out.txt").find("simplified within 0.25"), std::string::npos) << slurp("out.txt");
  EXPECT_EQ(run("--simplify -1 --out t.inc"), 2);
  EXPECT_NE(slurp("out.txt").find("--simplify"), std::string::npos) << slurp("out.txt");
  ASSERT_EQ(run("--simplify 0 --out u.inc"), 0) << slurp("out.txt");
  EXPECT_EQ(slurp("u.inc"), mesh2_sdl(extract(w, e)));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace povstream::mesh
