// The FreeSurface stage written by K server processes (each holding its share of 8 ranks' blocks, encoded
// by the adaptor's band encoder) against the same frame written by one process (SelfComm): the include is
// the same bytes, the problems are the same (once, not once per process), and the mesh read back from the
// K processes' include is closed and manifold across the seams between their slabs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "check.hpp"  // tests/mesh
#include "povstream/server/cluster/mpi_comm.hpp"
#include "povstream/server/stages/surface_stage.hpp"
#include "povstream/scene/freesurface.hpp"
#include "share.hpp"
#include "surface_frames.hpp"

namespace povstream::server::cluster {
namespace {

namespace fs = std::filesystem;
using server::test::dam;
using server::test::dam_blocks;
using server::test::dam_index;
using server::test::kDamDomain;

std::unique_ptr<Comm> world() {
  return make_mpi_comm(MPI_COMM_WORLD);
}

RunConfig run_of(std::optional<double> smoothsurface, double simplify = 0, std::optional<int> digits = {}) {
  RunConfig run;
  run.domain.cells = kDamDomain;
  config::FreeSurfaceSpec spec;
  spec.smoothsurface = smoothsurface;
  spec.simplify = simplify;
  spec.digits = digits;
  run.povray.freesurface = spec;
  return run;
}

// Every process's problems, in process order, on process 0.
std::vector<std::string> gather_problems(Comm& c, const std::vector<std::string>& mine) {
  std::string joined;
  for (const auto& p : mine) joined += p + '\n';
  std::vector<std::string> all;
  for (const Bytes& b : c.gather(Bytes(joined.begin(), joined.end()), 0)) {
    std::istringstream in(std::string(b.begin(), b.end()));
    for (std::string line; std::getline(in, line);) all.push_back(line);
  }
  return all;
}

// The mesh2 of an include, read back: its vertices and faces (normals are not needed for the topology).
mesh::Mesh parse_mesh2(const std::string& inc) {
  mesh::Mesh m;
  auto items = [&](const std::string& section, auto&& add) {
    const auto at = inc.find(section + " {");
    if (at == std::string::npos) return;
    std::istringstream in(inc.substr(at + section.size() + 2));
    std::size_t n = 0;
    char comma = 0;
    in >> n;
    for (std::size_t i = 0; i < n; ++i) {
      char c = 0;
      double a = 0, b = 0, d = 0;
      in >> comma >> c >> a >> c >> b >> c >> d >> c;
      add(a, b, d);
    }
  };
  // POV-Ray's <x, z, y> back to (x, y, z).
  items("vertex_vectors", [&](double x, double z, double y) { m.vertices.push_back({x, y, z}); });
  items("face_indices", [&](double a, double b, double c) {
    m.triangles.push_back({std::uint32_t(a), std::uint32_t(b), std::uint32_t(c)});
  });
  return m;
}

// What this process's stage writes with K processes, and on process 0 what one process writes.
struct Written {
  std::string k_text, one_text;
  WrittenFrame k, one;
  std::vector<std::string> k_problems;  // every process's, on process 0
};

Written write_both(const RunConfig& run, const CompleteFrame& whole) {
  auto c = world();
  test::SharedDir dir(*c);
  if (c->rank() == 0) {
    fs::create_directories(dir / "k/dat");
    fs::create_directories(dir / "one/dat");
  }
  c->all(true);  // the directories exist before anyone writes
  const stages::SurfaceStage stage;
  const CompleteFrame mine = test::share(whole, *c);
  Written w;
  stage.write(run, mine, dir / "k", w.k);
  w.k_problems = gather_problems(*c, w.k.problems);
  const std::string rel = scene::freesurface_frame_path(whole.frame);
  if (c->rank() == 0) {
    stage.write(run, whole, dir / "one", w.one);
    w.k_text = test::slurp(dir / ("k/" + rel));
    w.one_text = test::slurp(dir / ("one/" + rel));
    EXPECT_EQ(test::files_under(dir / "k"), test::files_under(dir / "one"));
  } else {
    EXPECT_TRUE(w.k.files.empty()) << "a file written together is listed by process 0 only";
  }
  c->all(true);  // process 0 has read the files before it removes the directory
  return w;
}

// The K processes' include is the one process's, byte for byte; the problems are the same ones; the mesh
// is closed and manifold.
void expect_same_as_one_process(const RunConfig& run, const CompleteFrame& whole, bool expect_mesh = true) {
  const Written w = write_both(run, whole);
  auto c = world();
  if (c->rank() != 0) return;
  ASSERT_FALSE(w.one_text.empty());
  EXPECT_TRUE(w.k_text == w.one_text) << c->size() << " processes wrote another include than one ("
                                      << w.k_text.size() << " bytes, one process " << w.one_text.size() << ")";
  EXPECT_EQ(w.k.files, w.one.files);
  EXPECT_EQ(w.k.bytes, w.one.bytes);
  auto sorted = [](std::vector<std::string> v) {
    std::sort(v.begin(), v.end());
    return v;
  };
  EXPECT_EQ(sorted(w.k_problems), sorted(w.one.problems));
  const bool has_mesh = w.k_text.find("mesh2 {") != std::string::npos;
  EXPECT_EQ(has_mesh, expect_mesh && !run.povray.freesurface->glyphs());
  if (!has_mesh) return;
  const mesh::Mesh m = parse_mesh2(w.k_text);
  ASSERT_FALSE(m.triangles.empty());
  const auto t = mesh::test::check(m);
  EXPECT_EQ(t.boundary_edges, 0u) << t.str();
  EXPECT_EQ(t.non_manifold_edges, 0u) << t.str();
  EXPECT_EQ(t.misoriented_edges, 0u) << t.str();
  EXPECT_EQ(t.bad_index, 0u) << t.str();
  EXPECT_EQ(t.unused_vertices, 0u) << t.str();
  EXPECT_GT(t.volume, 0) << t.str();
}

template <class T>
CompleteFrame frame_of(const std::vector<T>& f, double iso, const std::vector<float>* normals = nullptr) {
  return server::test::surface_frame(f, kDamDomain, dam_blocks(8), iso, normals);
}

// A fill level of `r` cells' reach around a centre (cells), for drops.
float drop(int i, int j, int k, double x, double y, double z, double r) {
  const double d = std::sqrt((i - x) * (i - x) + (j - y) * (j - y) + (k - z) * (k - z));
  return float(std::clamp(r + 0.5 - d, 0.0, 1.0));
}

// The dam's surface crosses every seam between the slabs (in z) of 2 and 3 processes; it has a NaN, an
// infinity, a value at the iso level, a one-cell sheet (normals from the triangles) and a drop.
TEST(ClusterSurface, TheDamIsTheSameMeshOnEveryProcessCount) {
  for (double iso : {0.5, 0.1}) expect_same_as_one_process(run_of(iso), frame_of(dam(11.2), iso));
  expect_same_as_one_process(run_of(0.5, 0, 2), frame_of(dam(11.2), 0.5));  // digits 2
}

// Flat surfaces exactly on the seam planes of 2 and 3 processes (and one plane off), the values on the
// plane exactly at the iso level.
TEST(ClusterSurface, SurfacesOnTheSeamPlanesAtTheIsoLevel) {
  std::vector<float> f(server::test::dam_cells(), 0.f);
  for (int k = 1; k <= kDamDomain[2]; ++k)
    for (int j = 1; j <= kDamDomain[1]; ++j)
      for (int i = 1; i <= kDamDomain[0]; ++i) {
        const int plane = i <= 5 ? 5 : i <= 10 ? 8 : i <= 15 ? 11 : i <= 20 ? 7 : 10;  // sample planes
        const int z = k - 1;
        f[dam_index(i, j, k)] = z < plane ? 1.f : z == plane ? 0.5f : 0.f;
      }
  expect_same_as_one_process(run_of(0.5), frame_of(f, 0.5));
}

// Noise across every seam: one-cell features whose vertices have no usable gradient of their own (it
// vanishes or points the wrong way) and take their triangles' normals, some of which lie in the slab below.
TEST(ClusterSurface, NoiseWhoseNormalsComeFromTrianglesAcrossTheSeams) {
  std::vector<float> f(server::test::dam_cells(), 0.f);
  for (int k = 2; k <= 15; ++k)
    for (int j = 2; j <= 19; ++j)
      for (int i = 12; i <= 23; ++i) {
        const std::size_t at = dam_index(i, j, k);
        f[at] = float(std::sin(0.7 * double(at)) * 0.5 + 0.5);
      }
  expect_same_as_one_process(run_of(0.5), frame_of(f, 0.5));
}

// The solver's normals (a NaN among them), pointing into the liquid: the majority flips them.
TEST(ClusterSurface, GivenNormals) {
  const auto f = dam(11.2);
  std::vector<float> n(3 * f.size(), 0.f);
  for (int k = 1; k <= kDamDomain[2]; ++k)
    for (int j = 1; j <= kDamDomain[1]; ++j)
      for (int i = 1; i <= kDamDomain[0]; ++i) {
        const std::size_t at = 3 * dam_index(i, j, k);
        const double x = i - 9.3, z = k - 11.2, len = std::sqrt(x * x + z * z + 1);
        n[at] = float(-x / len), n[at + 1] = float(-0.3 / len), n[at + 2] = float(-z / len);
      }
  n[3 * dam_index(9, 10, 11)] = std::numeric_limits<float>::quiet_NaN();
  expect_same_as_one_process(run_of(0.5), frame_of(f, 0.5, &n));
}

TEST(ClusterSurface, Float64FillLevels) {
  const auto f = dam(11.2);
  std::vector<double> d(f.begin(), f.end());
  d[dam_index(5, 5, 5)] = 0.5000000001;  // no float would keep it
  expect_same_as_one_process(run_of(0.5), frame_of(d, 0.5));
}

// Ranks that sent nothing: with 2 and 3 processes, a process holds no block at all.
TEST(ClusterSurface, AProcessWithNoBlocks) {
  for (const std::vector<int>& silent : {std::vector<int>{0, 1, 2, 3}, std::vector<int>{3, 4, 5}}) {
    CompleteFrame whole = frame_of(dam(11.2), 0.5);
    auto& ps = whole.payloads[PayloadKind::Surface];
    ps.erase(std::remove_if(ps.begin(), ps.end(),
                            [&](const Payload& p) {
                              return std::find(silent.begin(), silent.end(), p.rank) != silent.end();
                            }),
             ps.end());
    expect_same_as_one_process(run_of(0.5), whole);
  }
}

// A drop that lies wholly in the last slab of 2 and 3 processes: the others have no triangle.
TEST(ClusterSurface, ADropWhollyInsideOneSlab) {
  std::vector<float> f(server::test::dam_cells(), 0.f);
  for (int k = 1; k <= kDamDomain[2]; ++k)
    for (int j = 1; j <= kDamDomain[1]; ++j)
      for (int i = 1; i <= kDamDomain[0]; ++i) f[dam_index(i, j, k)] = drop(i, j, k, 12.4, 10.2, 14.7, 1.6);
  expect_same_as_one_process(run_of(0.5), frame_of(f, 0.5));
}

TEST(ClusterSurface, GlyphsSimplifyAndAnEmptySurface) {
  expect_same_as_one_process(run_of(std::nullopt), frame_of(dam(11.2), 0.5));
  // simplify: the one case where the mesh is gathered (to process 0)
  expect_same_as_one_process(run_of(0.5, 0.2), frame_of(dam(11.2), 0.5));
  expect_same_as_one_process(run_of(0.5), frame_of(std::vector<float>(server::test::dam_cells(), 0.f), 0.5),
                             false);
  CompleteFrame nothing;
  nothing.ranks = 8;
  expect_same_as_one_process(run_of(0.5), nothing, false);
}

// A process whose own step throws between two collectives (here process 1 is given another domain, so
// the planes the processes exchange do not fit: "sent planes this one does not hold") fails the frame on
// every process: each throws, none waits in a collective for one that left, and the next frame meets.
TEST(ClusterSurface, AStepThatThrowsOnOneProcessFailsTheFrameOnEvery) {
  auto c = world();
  if (c->size() == 1) GTEST_SKIP() << "one process has no one to wait for it";
  RunConfig run = run_of(0.5);
  if (c->rank() == 1) run.domain.cells[2] *= 2;
  const CompleteFrame whole = frame_of(dam(11.2), 0.5);
  const CompleteFrame mine = test::share(whole, *c);
  test::SharedDir dir(*c);
  if (c->rank() == 0) fs::create_directories(dir / "dat");
  c->all(true);
  const stages::SurfaceStage stage;
  WrittenFrame w;
  std::string error;
  try {
    stage.write(run, mine, dir.path(), w);
  } catch (const std::exception& e) {
    error = e.what();
  }
  EXPECT_FALSE(error.empty()) << "process " << c->rank() << " wrote the frame";
  const std::vector<std::string> errors = gather_problems(*c, {error});
  if (c->rank() == 0) {
    const auto own = std::count_if(errors.begin(), errors.end(), [](const std::string& e) {
      return e.find("sent planes this one does not hold") != std::string::npos;
    });
    EXPECT_GE(own, 1) << ::testing::PrintToString(errors);
    for (const std::string& e : errors)
      EXPECT_TRUE(e.find("sent planes") != std::string::npos ||
                  e == "another server process failed in this stage")
          << e;
  }
  expect_same_as_one_process(run_of(0.5), whole);  // the processes' collectives still meet
}

// Payloads without a freesurface block: ignored, said once.
TEST(ClusterSurface, NoFreesurfaceBlockIsSaidOnce) {
  auto c = world();
  RunConfig run = run_of(0.5);
  run.povray.freesurface.reset();
  const CompleteFrame whole = frame_of(dam(11.2), 0.5);
  WrittenFrame k;
  const stages::SurfaceStage stage;
  stage.write(run, test::share(whole, *c), "/nonexistent", k);
  const auto problems = gather_problems(*c, k.problems);
  if (c->rank() == 0) {
    WrittenFrame one;
    stage.write(run, whole, "/nonexistent", one);
    EXPECT_EQ(problems, one.problems);
    ASSERT_EQ(problems.size(), 1u);
  }
}

}  // namespace
}  // namespace povstream::server::cluster
