// The free surface from fill levels, end to end: each rank's block is encoded by the adaptor's band
// encoder (adaptor/src/surface.hpp) and sent by raw DEALER ranks (wire_client.hpp) to the real server,
// whose FreeSurface stage rebuilds the frame's volume and meshes it once.
//   - band == dense: the volume rebuilt from the bands gives the mesh of the dense field, bitwise
//   - 1, 2, 4 and 8 ranks give the same dat/FreeSurface_0.inc, byte for byte
//   - `povstream mesh` on the dense volume writes the server's mesh2 text, byte for byte
//   - the real POV-Ray renders Listing 11's water with Listing 12's block where the surface is, the glyph
//     mode, an empty frame, and an early frame after later ones (timestep)
#include "povstream/server/stages/surface_stage.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <thread>

#include "povstream/config/parameter_file.hpp"
#include "povstream/mesh/marching_cubes.hpp"
#include "povstream/mesh/simplify.hpp"
#include "povstream/scene/atomic_file.hpp"
#include "povstream/server/server.hpp"
#include "povstream/test/files.hpp"
#include "povstream/wire/cell_mask.hpp"
#include "surface_frames.hpp"
#include "wire_client.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;
using povstream::config::CellBox;
using povstream::server::test::box;
using povstream::server::test::WireClient;
namespace wire = povstream::wire;
namespace mesh = povstream::mesh;

using povstream::test::slurp;

namespace {

constexpr std::uint64_t kRun = 0x5eaf, kDigest = 0x5eaf5;
constexpr std::array<int, 3> kDomain = povstream::server::test::kDamDomain;
const fs::path kFixtures = SURFACE_FIXTURES;

std::size_t cells() {
  return std::size_t(kDomain[0]) * kDomain[1] * kDomain[2];
}

using povstream::server::test::dam;
using povstream::server::test::dam_blocks;
using Message = povstream::server::test::SurfaceMessage;

std::vector<CellBox> blocks(int n) {
  return dam_blocks(n);
}

std::vector<Message> encode_block(const std::vector<float>& f, const CellBox& b, std::uint64_t frame,
                                  std::uint32_t patch, double iso) {
  return povstream::server::test::encode_surface_block(f, kDomain, b, frame, patch, iso);
}

// The frame as the server's ingest would hand it to the stage (for the in-process tests).
povstream::server::CompleteFrame frame_of(const std::vector<float>& f, int ranks, double iso) {
  return povstream::server::test::surface_frame(f, kDomain, blocks(ranks), iso);
}

mesh::Mesh dense_mesh(const std::vector<float>& f, double iso) {
  mesh::VolumeView<float> v;
  v.values = f.data();
  v.dims = kDomain;
  mesh::ExtractOptions o;
  o.iso = iso;
  return mesh::extract(v, o);
}

bool bitwise_equal(const mesh::Mesh& a, const mesh::Mesh& b) {
  auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0;
  };
  return same(a.vertices, b.vertices) && same(a.normals, b.normals) && same(a.triangles, b.triangles) &&
         a.non_finite_samples == b.non_finite_samples;
}

TEST(SurfaceBand, TheVolumeRebuiltFromBandsMeshesAsTheDenseField) {
  for (double iso : {0.5, 0.25, 0.1}) {
    const auto f = dam(11.2);
    const mesh::Mesh want = dense_mesh(f, iso);
    ASSERT_FALSE(want.empty());
    EXPECT_EQ(want.non_finite_samples, 2u);
    povstream::server::RunConfig run;
    run.domain.cells = kDomain;
    for (int ranks : {1, 2, 4, 8}) {
      std::vector<std::string> problems;
      const auto vol = povstream::server::stages::rebuild_fill_levels(run, frame_of(f, ranks, iso), problems);
      EXPECT_TRUE(problems.empty()) << problems[0];
      EXPECT_EQ(vol.blocks, blocks(ranks).size());
      const mesh::Mesh got = povstream::server::stages::mesh_fill_levels(vol, iso);
      EXPECT_TRUE(bitwise_equal(got, want)) << ranks << " ranks, iso " << iso << ": " << got.triangles.size()
                                            << " triangles, dense " << want.triangles.size();
      EXPECT_EQ(mesh::mesh2_sdl(got), mesh::mesh2_sdl(want));
    }
  }
}

// --- through the real server -----------------------------------------------------------------------------

const char* kMeshPrm = R"(
povray {
  PovVisType { id 2; texture pigment { rgb <0.2, 0.4, 1> }; }
}
freesurface { povvistype 2; smoothsurface 0.5; }
)";

struct Resource {
  std::string file, content;
};

// Serves the frames (each a whole-domain field) from `ranks` raw ranks; the server's output in `out`.
void serve(const std::string& prm, const std::vector<Resource>& resources,
           const std::vector<std::vector<float>>& frames, int ranks, const fs::path& out, double iso = 0.5) {
  povstream::server::ServeOptions o;
  o.listen = "tcp://127.0.0.1:*";
  o.out = out.string();
  o.exit_after_run = true;
  povstream::server::Server server(o);
  std::atomic<bool> stop{false};
  std::atomic<int> rc{-2};
  std::thread t([&] { rc = server.run(stop); });
  {
    const auto bs = blocks(ranks);
    const auto n = static_cast<std::uint32_t>(bs.size());
    std::vector<std::unique_ptr<WireClient>> rs;
    for (std::uint32_t r = 0; r < n; ++r) {
      rs.push_back(std::make_unique<WireClient>(server.bound_endpoint(), r, kRun));
      rs.back()->hello(n, kDigest);
    }
    auto h = rs[0]->header();
    auto* c = h.mutable_config();
    c->set_parameter_path("run.prm");
    c->set_parameter_text(prm);
    for (int d : kDomain) c->add_domain(d);
    c->set_dx(1.0);
    c->set_config_digest(kDigest);
    for (std::size_t i = 0; i < resources.size(); ++i) {
      auto* res = c->add_resources();
      res->set_index(std::uint32_t(i));
      res->set_file(resources[i].file);
      res->set_content(resources[i].content);
    }
    rs[0]->send(h);
    for (std::size_t fr = 0; fr < frames.size(); ++fr)
      for (std::uint32_t r = 0; r < n; ++r) {
        const auto msgs = encode_block(frames[fr], bs[r], fr, 0, iso);
        for (const Message& m : msgs) {
          auto hh = rs[r]->header();
          *hh.mutable_payload() = m.p;
          rs[r]->send(hh, m.bulk.data(), m.bulk.size());
        }
        rs[r]->end_of_frame(fr, std::int64_t(fr), std::uint32_t(msgs.size()), kDigest);
      }
    for (auto& r : rs) r->bye(frames.size(), frames.size(), 0);
    for (auto& r : rs)
      for (auto end = steady_clock::now() + seconds(60); steady_clock::now() < end;) {
        const auto a = r->receive(milliseconds(100));
        if (a && a->has_ack() && a->ack().bye()) break;
      }
  }
  t.join();
  ASSERT_EQ(rc, 0);
  ASSERT_EQ(server.counters().frames_written, frames.size());
}

fs::path temp(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("povstream-surface-" + std::to_string(getpid()) + "-" + name);
  fs::remove_all(p);
  return p;
}

// The mesh2 text of a frame's include: what follows its `#declare povstream_freesurface =` line.
std::string mesh2_of(const std::string& inc) {
  const std::string decl = "#declare povstream_freesurface =\n";
  const auto at = inc.find(decl);
  return at == std::string::npos ? "" : inc.substr(at + decl.size());
}

TEST(SurfaceStage, OneTwoFourAndEightRanksWriteTheSameMeshAsPovstreamMesh) {
  const auto f = dam(11.2);
  std::string first;
  for (int ranks : {1, 2, 4, 8}) {
    const fs::path out = temp("ranks" + std::to_string(ranks));
    serve(kMeshPrm, {}, {f}, ranks, out);
    if (HasFatalFailure()) return;
    const std::string inc = slurp(out / "dat/FreeSurface_0.inc");
    ASSERT_NE(inc.find("mesh2 {"), std::string::npos) << inc.substr(0, 400);
    if (first.empty())
      first = inc;
    else
      EXPECT_TRUE(inc == first) << ranks << " ranks wrote another mesh than 1 rank";
    const std::string globals = slurp(out / "Globals.inc");
    EXPECT_NE(globals.find("#include concat(\"dat/FreeSurface_\", str(timestep,0,0), \".inc\")"),
              std::string::npos)
        << globals;
    fs::remove_all(out);
  }
  // `povstream mesh` on the dense volume: the same bytes.
  const fs::path dir = temp("cli");
  fs::create_directories(dir);
  {
    std::ofstream raw(dir / "dam.raw", std::ios::binary);
    raw.write(reinterpret_cast<const char*>(f.data()), std::streamsize(f.size() * sizeof(float)));
  }
  const std::string cmd = "'" POVSTREAM_EXE "' mesh --in '" + (dir / "dam.raw").string() +
                          "' --dims 24,20,16 --type f32 --iso 0.5 --out '" + (dir / "dam.inc").string() +
                          "' > '" + (dir / "log").string() + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / "log");
  const std::string cli = slurp(dir / "dam.inc");
  ASSERT_FALSE(cli.empty());
  EXPECT_TRUE(mesh2_of(first) == cli) << "the server's mesh2 differs from povstream mesh's";
  EXPECT_EQ(cli, mesh::mesh2_sdl(dense_mesh(f, 0.5)));
  fs::remove_all(dir);
}

// The freesurface block's `digits` sets the decimals of the frame's mesh2, as `povstream mesh --digits`.
TEST(SurfaceStage, DigitsKeySetsTheMeshDecimals) {
  const auto f = dam(11.2);
  std::string prm = kMeshPrm;
  prm.replace(prm.find("smoothsurface 0.5;"), 18, "smoothsurface 0.5; digits 2;");
  const fs::path out = temp("digits");
  serve(prm, {}, {f}, 2, out);
  if (HasFatalFailure()) return;
  const std::string inc = slurp(out / "dat/FreeSurface_0.inc");
  const auto m = dense_mesh(f, 0.5);
  EXPECT_TRUE(mesh2_of(inc) == mesh::mesh2_sdl(m, {}, 2)) << mesh2_of(inc).substr(0, 300);
  EXPECT_FALSE(mesh2_of(inc) == mesh::mesh2_sdl(m)) << "digits 2 wrote the default's text";
  fs::remove_all(out);
}

TEST(SurfaceStage, SimplifyWritesTheSameMeshAsPovstreamMeshSimplify) {
  const auto f = dam(11.2);
  const fs::path out = temp("simplify");
  std::string prm = kMeshPrm;
  prm.replace(prm.find("smoothsurface 0.5;"), 18, "smoothsurface 0.5; simplify 0.2;");
  serve(prm, {}, {f}, 2, out);
  if (HasFatalFailure()) return;
  const std::string served = mesh2_of(slurp(out / "dat/FreeSurface_0.inc"));
  mesh::SimplifyOptions so;
  so.max_distance = 0.2;
  const mesh::Mesh dense = dense_mesh(f, 0.5), simple = mesh::simplify(dense, so);
  EXPECT_LT(simple.triangles.size(), dense.triangles.size());
  EXPECT_TRUE(served == mesh::mesh2_sdl(simple)) << "the server's simplified mesh2 differs from the library's";
  fs::remove_all(out);
}

TEST(SurfaceStage, RefusesWhatItCannotUseWithAReason) {
  povstream::server::RunConfig run;
  run.domain.cells = kDomain;
  auto frame = frame_of(dam(11.2), 2, 0.5);
  auto& ps = frame.payloads[povstream::server::PayloadKind::Surface];
  // Rank 1 loses its VALUES part; rank 0's band values are cut short.
  ps.erase(std::remove_if(ps.begin(), ps.end(),
                          [](const auto& p) { return p.rank == 1 && p.sub == wire::SURFACE_PART_VALUES; }),
           ps.end());
  for (auto& p : ps)
    if (p.rank == 0 && p.sub == wire::SURFACE_PART_VALUES) p.records -= 1;
  std::vector<std::string> problems;
  const auto vol = povstream::server::stages::rebuild_fill_levels(run, frame, problems);
  ASSERT_EQ(problems.size(), 3u);
  EXPECT_EQ(problems[0], "rank 1 surface block 0 has no SURFACE_PART_VALUES part: skipped");
  EXPECT_NE(problems[1].find("rank 0 surface block 0: "), std::string::npos) << problems[1];
  EXPECT_NE(problems[1].find(" band values for a band of "), std::string::npos) << problems[1];
  EXPECT_EQ(problems[2],
            "the frame's surface blocks cover 0 cells of the 7680 in the domain (the others count as gas)");
  EXPECT_EQ(vol.blocks, 0u);
}

TEST(SurfaceIngest, RefusesMalformedSurfacePayloadsWithAReason) {
  povstream::server::ServeOptions o;
  o.listen = "tcp://127.0.0.1:*";
  o.out = temp("ingest").string();
  o.exit_after_run = true;
  povstream::server::Server server(o);
  std::atomic<bool> stop{false};
  std::atomic<int> rc{-2};
  std::thread t([&] { rc = server.run(stop); });
  {
    WireClient r(server.bound_endpoint(), 0, kRun);
    r.hello(1, kDigest);
    r.config(kMeshPrm, kDomain, kDigest);
    const auto f = dam(11.2);
    auto msgs = encode_block(f, blocks(1)[0], 0, 0, 0.5);
    auto send = [&](Message m) {
      auto h = r.header();
      *h.mutable_payload() = m.p;
      r.send(h, m.bulk.data(), m.bulk.size());
    };
    Message bad_part = msgs[0];
    bad_part.p.set_sub(7);
    send(bad_part);
    Message bad_digest = msgs[1];
    bad_digest.p.set_digest(bad_digest.p.digest() + 1);
    send(bad_digest);
    Message short_values = msgs[2];
    short_values.bulk.resize(short_values.bulk.size() - 4);
    send(short_values);
    Message values_as_box = msgs[2];
    *values_as_box.p.mutable_box() = msgs[0].p.box();
    send(values_as_box);
    for (const Message& m : msgs) send(m);  // and the good ones: the frame is written
    r.end_of_frame(0, 0, 3, kDigest);
    r.bye(1, 1, 0);
    for (auto end = steady_clock::now() + seconds(60); steady_clock::now() < end;) {
      const auto a = r.receive(milliseconds(100));
      if (a && a->has_ack() && a->ack().bye()) break;
    }
  }
  t.join();
  ASSERT_EQ(rc, 0);
  EXPECT_EQ(server.counters().rejected, 4u);
  EXPECT_EQ(server.counters().frames_written, 1u);
  EXPECT_NE(slurp(fs::path(o.out) / "dat/FreeSurface_0.inc").find("mesh2 {"), std::string::npos);
  fs::remove_all(o.out);
}

// --- pictures --------------------------------------------------------------------------------------------

struct Picture {
  int w = 0, h = 0;
  std::string rgb;
  std::string log;
  bool ok = false;
  // Mean colour over cells (x0..x1, z0..z1) of the domain (orthographic view along +y).
  std::array<double, 3> mean(double x0, double x1, double z0, double z1) const {
    std::array<double, 3> s{0, 0, 0};
    int n = 0;
    for (int py = 0; py < h; ++py)
      for (int px = 0; px < w; ++px) {
        const double x = (px + 0.5) * kDomain[0] / w, z = kDomain[2] - (py + 0.5) * kDomain[2] / h;
        if (x < x0 || x > x1 || z < z0 || z > z1) continue;
        for (int c = 0; c < 3; ++c)
          s[c] += static_cast<unsigned char>(rgb[3 * (std::size_t(py) * w + px) + c]) / 255.0;
        ++n;
      }
    for (double& c : s) c /= std::max(n, 1);
    return s;
  }
  // Share of pixels in the region that are not the white background.
  double covered(double x0, double x1, double z0, double z1) const {
    int n = 0, hit = 0;
    for (int py = 0; py < h; ++py)
      for (int px = 0; px < w; ++px) {
        const double x = (px + 0.5) * kDomain[0] / w, z = kDomain[2] - (py + 0.5) * kDomain[2] / h;
        if (x < x0 || x > x1 || z < z0 || z > z1) continue;
        ++n;
        const unsigned char* p =
            reinterpret_cast<const unsigned char*>(rgb.data()) + 3 * (std::size_t(py) * w + px);
        hit += (p[0] < 230 || p[1] < 230 || p[2] < 230);
      }
    return double(hit) / std::max(n, 1);
  }
};

// Renders frame `timestep` of the server's output: Globals.inc, an orthographic camera looking along the
// solver's +y at the whole x-z face of the domain, a white background and a light.
Picture render(const fs::path& out, int timestep) {
  std::ofstream(out / "view.pov") << "#include \"Globals.inc\"\n"
                                     "camera { orthographic location <12, 8, -60> look_at <12, 8, 0>\n"
                                     "         right <24, 0, 0> up <0, 16, 0> }\n"
                                     "light_source { <12, 40, -60> rgb 1 }\n"
                                     "background { rgb 1 }\n";
  Picture p;
  p.w = 96;
  p.h = 64;
  const std::string png = "view" + std::to_string(timestep) + ".ppm";
  const std::string cmd = "cd '" + out.string() + "' && '" POVRAY_EXECUTABLE "' -D +FP +W96 +H64 -A " +
                          "Declare=timestep=" + std::to_string(timestep) + " +Iview.pov +O" + png +
                          " > povray.log 2>&1 < /dev/null";
  const int status = std::system(cmd.c_str());
  p.log = slurp(out / "povray.log");
  p.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  const std::string ppm = slurp(out / png);
  const auto at = ppm.find("\n255\n");
  if (at != std::string::npos) p.rgb = ppm.substr(at + 5);
  p.ok = p.ok && p.rgb.size() == std::size_t(p.w) * p.h * 3;
  return p;
}

// Listing 12's povray block with Listing 11's material as its resource.
std::string listing12_prm(bool smooth) {
  std::string prm = slurp(kFixtures / "listing12-freesurface.prm");
  const auto at = prm.find("povray {");
  prm.insert(at + 8, "\n   resource { file listing11-freesurface-material.inc; }\n");
  if (!smooth) prm.replace(prm.find("smoothsurface 0.5;"), 18, "");
  return prm;
}

TEST(SurfaceRender, Listing11WaterShowsWhereTheSurfaceIsAndAnOldFrameKeepsItsOwn) {
  const fs::path out = temp("render");
  const std::vector<Resource> res{
      {"listing11-freesurface-material.inc", slurp(kFixtures / "listing11-freesurface-material.inc")}};
  // Frame 0: a low pool; frame 1: the full dam; frame 2: nothing at all.
  serve(listing12_prm(true), res, {dam(5.2, false), dam(11.2, false), std::vector<float>(cells(), 0.f)}, 4,
        out);
  if (HasFatalFailure()) return;
  EXPECT_EQ(slurp(out / "dat/FreeSurface_2.inc").find("mesh2 {"), std::string::npos)
      << "an empty surface writes no mesh2";
  const Picture full = render(out, 1), low = render(out, 0), empty = render(out, 2);
  ASSERT_TRUE(full.ok) << full.log;
  ASSERT_TRUE(low.ok) << low.log;
  ASSERT_TRUE(empty.ok) << "an empty frame renders: " << empty.log;
  // Through 20 cells of water the background loses red and green to WaterInt's absorption.
  const auto water = full.mean(1, 7, 1, 9), air = full.mean(13, 23, 1, 14);
  EXPECT_GT(water[2] - water[0], 0.25) << "water " << water[0] << " " << water[1] << " " << water[2];
  EXPECT_LT(air[2] - air[0], 0.02) << "air " << air[0] << " " << air[1] << " " << air[2];
  // Frame 0, rendered after frame 1 was written: water only up to ~5.
  const auto low_water = low.mean(1, 7, 1, 4), low_air = low.mean(1, 7, 7, 9);
  EXPECT_GT(low_water[2] - low_water[0], 0.25);
  EXPECT_LT(low_air[2] - low_air[0], 0.02) << "frame 0 shows frame 1's water";
  EXPECT_LT(empty.covered(0, 24, 0, 16), 0.01);
  if (!HasFailure() && !std::getenv("KEEP")) fs::remove_all(out);
}

TEST(SurfaceRender, GlyphModeDrawsConesOnTheSurface) {
  const fs::path out = temp("glyphs");
  const std::vector<Resource> res{
      {"listing11-freesurface-material.inc", slurp(kFixtures / "listing11-freesurface-material.inc")}};
  std::string prm = listing12_prm(false);
  prm.replace(prm.find("povvistype 2;", prm.find("freesurface")), 13, "");  // the default look: opaque
  serve(prm, res, {dam(11.2, false)}, 2, out);
  if (HasFatalFailure()) return;
  const std::string inc = slurp(out / "dat/FreeSurface_0.inc");
  EXPECT_NE(inc.find("cone {"), std::string::npos);
  EXPECT_EQ(inc.find("mesh2 {"), std::string::npos);
  const Picture p = render(out, 0);
  ASSERT_TRUE(p.ok) << p.log;
  EXPECT_GT(p.covered(1, 8, 1, 10), 0.15) << "glyphs on the dam's front face";
  EXPECT_LT(p.covered(13, 23, 1, 14), 0.01) << "nothing where there is no surface";
  if (!HasFailure() && !std::getenv("KEEP")) fs::remove_all(out);
}

}  // namespace
