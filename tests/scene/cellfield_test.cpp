// The CellField builder and its SDL: boxes cover exactly the selected cells, the wireframe is exactly the
// cells' edges, and the real POV-Ray renders the merged scene as the one with one box per cell.
#include "povstream/scene/cellfield.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "support.hpp"

namespace povstream::scene {
namespace {

using test::TempDir;

config::CellBox make_box(std::array<int, 3> lo, std::array<int, 3> hi) {
  config::CellBox b;
  b.lo = lo;
  b.hi = hi;
  return b;
}

std::vector<std::uint8_t> random_mask(const config::CellBox& b, double p, unsigned seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution coin(p);
  std::vector<std::uint8_t> m(std::size_t(b.cells()));
  for (auto& c : m) c = coin(rng);
  return m;
}

// Solid spheres of radius r around random centres until `fraction` of the cells are selected.
std::vector<std::uint8_t> porous_mask(const config::CellBox& b, double fraction, double r, unsigned seed) {
  const auto s = b.size();
  std::vector<std::uint8_t> m(std::size_t(b.cells()), 0);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::size_t solid = 0;
  while (solid < fraction * m.size()) {
    const double c[3] = {u(rng) * s[0], u(rng) * s[1], u(rng) * s[2]};
    for (int k = 0; k < s[2]; ++k)
      for (int j = 0; j < s[1]; ++j)
        for (int i = 0; i < s[0]; ++i) {
          const double dx = i + 0.5 - c[0], dy = j + 0.5 - c[1], dz = k + 0.5 - c[2];
          auto& cell = m[(std::size_t(k) * s[1] + j) * s[0] + i];
          if (dx * dx + dy * dy + dz * dz <= r * r && !cell) cell = 1, ++solid;
        }
  }
  return m;
}

std::size_t index(const config::CellBox& b, int x, int y, int z) {
  const auto s = b.size();
  return (std::size_t(z - b.lo[2]) * s[1] + (y - b.lo[1])) * s[0] + (x - b.lo[0]);
}

bool enclosed(const std::vector<std::uint8_t>& m, const config::CellBox& b, int x, int y, int z) {
  auto sel = [&](int i, int j, int k) {
    if (i < b.lo[0] || j < b.lo[1] || k < b.lo[2] || i > b.hi[0] || j > b.hi[1] || k > b.hi[2]) return false;
    return m[index(b, i, j, k)] != 0;
  };
  return sel(x, y, z) && sel(x - 1, y, z) && sel(x + 1, y, z) && sel(x, y - 1, z) && sel(x, y + 1, z) &&
         sel(x, y, z - 1) && sel(x, y, z + 1);
}

// How many boxes cover each cell.
std::vector<int> coverage(const CellGeometry& g, const config::CellBox& b) {
  std::vector<int> c(std::size_t(b.cells()), 0);
  for (const auto& box : g.boxes) {
    EXPECT_TRUE(b.contains(box)) << box.str() << " outside " << b.str();
    if (!b.contains(box)) continue;
    for (int z = box.lo[2]; z <= box.hi[2]; ++z)
      for (int y = box.lo[1]; y <= box.hi[1]; ++y)
        for (int x = box.lo[0]; x <= box.hi[0]; ++x) ++c[index(b, x, y, z)];
  }
  return c;
}

void expect_exact_cover(const std::vector<std::uint8_t>& m, const config::CellBox& b,
                        const CellBuildOptions& o, const std::string& what) {
  const CellGeometry g = build_cell_geometry(m.data(), b, o);
  const auto cov = coverage(g, b);
  std::size_t selected = 0, uncovered = 0;
  for (int z = b.lo[2]; z <= b.hi[2]; ++z)
    for (int y = b.lo[1]; y <= b.hi[1]; ++y)
      for (int x = b.lo[0]; x <= b.hi[0]; ++x) {
        const std::size_t i = index(b, x, y, z);
        selected += m[i];
        if (!m[i]) {
          ASSERT_EQ(cov[i], 0) << what << ": unselected cell <" << x << "," << y << "," << z << "> covered";
        } else if (cov[i] == 0) {
          ++uncovered;
          ASSERT_TRUE(o.cull_hidden && enclosed(m, b, x, y, z))
              << what << ": visible selected cell <" << x << "," << y << "," << z << "> not covered";
        } else if (!o.merge) {
          ASSERT_EQ(cov[i], 1) << what << ": one box per cell, cell covered " << cov[i] << " times";
        }
      }
  EXPECT_EQ(g.cells, selected) << what;
  EXPECT_EQ(g.hidden, uncovered) << what;
  if (!o.merge) EXPECT_EQ(g.boxes.size() + g.hidden, selected) << what;
}

TEST(CellGeometry, BoxesCoverExactlyTheSelectedVisibleCells) {
  const config::CellBox boxes[] = {make_box({1, 1, 1}, {17, 13, 9}), make_box({5, 3, 2}, {5, 30, 7}),
                                   make_box({10, 20, 30}, {29, 21, 45}), make_box({1, 1, 1}, {1, 1, 1})};
  unsigned seed = 1;
  for (const auto& b : boxes)
    for (double p : {0.0, 0.1, 0.4, 0.8, 0.97, 1.0})
      for (int rep = 0; rep < 3; ++rep, ++seed) {
        const auto m = random_mask(b, p, seed);
        const std::string what = b.str() + " p=" + std::to_string(p) + " seed " + std::to_string(seed);
        expect_exact_cover(m, b, {true, true, false}, what + " merged, culled");
        expect_exact_cover(m, b, {true, false, false}, what + " merged");
        expect_exact_cover(m, b, {false, false, false}, what + " per cell");
        expect_exact_cover(m, b, {false, true, false}, what + " per cell, culled");
      }
  const auto b = make_box({1, 1, 1}, {40, 40, 20});
  const auto m = porous_mask(b, 0.4, 4, 7);
  expect_exact_cover(m, b, {true, true, false}, "porous merged");
}

TEST(CellGeometry, MergesFarBelowOneBoxPerCell) {
  const auto b = make_box({1, 1, 1}, {60, 60, 30});
  const auto m = porous_mask(b, 0.4, 6, 3);
  const CellGeometry merged = build_cell_geometry(m.data(), b, {true, true, false});
  const CellGeometry per_cell = build_cell_geometry(m.data(), b, {false, false, false});
  EXPECT_EQ(per_cell.boxes.size(), per_cell.cells);
  EXPECT_GE(per_cell.boxes.size(), 20 * merged.boxes.size())
      << per_cell.boxes.size() << " cells, " << merged.boxes.size() << " merged boxes";
}

TEST(CellGeometry, AFullBlockIsOneBoxAndEnclosedCellsAreLeftOutPerCell) {
  const auto b = make_box({3, 4, 5}, {12, 11, 10});
  const std::vector<std::uint8_t> m(std::size_t(b.cells()), 1);
  const CellGeometry merged = build_cell_geometry(m.data(), b, {true, true, false});
  ASSERT_EQ(merged.boxes.size(), 1u);
  EXPECT_EQ(merged.boxes[0], b);
  const CellGeometry culled = build_cell_geometry(m.data(), b, {false, true, false});
  EXPECT_EQ(culled.hidden, std::size_t(8 * 6 * 4));  // the inner cells
  EXPECT_EQ(culled.boxes.size(), std::size_t(b.cells() - 8 * 6 * 4));
}

TEST(CellGeometry, RefusesAMaskThatIsNotZeroOrOne) {
  const auto b = make_box({1, 1, 1}, {2, 2, 2});
  std::vector<std::uint8_t> m(8, 0);
  m[5] = 7;
  EXPECT_THROW(build_cell_geometry(m.data(), b, {}), std::invalid_argument);
}

// The 12 edges of every selected cell, deduplicated: what the report's per-cell wireframe draws.
std::set<CellEdge> per_cell_edges(const std::vector<std::uint8_t>& m, const config::CellBox& b) {
  std::set<CellEdge> e;
  for (int z = b.lo[2]; z <= b.hi[2]; ++z)
    for (int y = b.lo[1]; y <= b.hi[1]; ++y)
      for (int x = b.lo[0]; x <= b.hi[0]; ++x) {
        if (!m[index(b, x, y, z)]) continue;
        const std::array<int, 3> lo{x - 1, y - 1, z - 1};
        for (int axis = 0; axis < 3; ++axis) {
          const int a = (axis + 1) % 3, c = (axis + 2) % 3;
          for (int da = 0; da <= 1; ++da)
            for (int dc = 0; dc <= 1; ++dc) {
              auto p = lo;
              p[a] += da;
              p[c] += dc;
              e.insert({p, axis});
            }
        }
      }
  return e;
}

TEST(CellEdges, AreExactlyTheSelectedCellsEdgesEachOnce) {
  unsigned seed = 11;
  for (const auto& b :
       {make_box({1, 1, 1}, {9, 7, 5}), make_box({4, 2, 8}, {4, 9, 12}), make_box({1, 1, 1}, {1, 1, 1})})
    for (double p : {0.0, 0.2, 0.5, 1.0}) {
      const auto m = random_mask(b, p, seed++);
      const auto edges = cell_edges(m.data(), b);
      const std::set<CellEdge> unique(edges.begin(), edges.end());
      EXPECT_EQ(unique.size(), edges.size()) << "an edge drawn twice";
      EXPECT_EQ(unique, per_cell_edges(m, b)) << b.str() << " p=" << p;
    }
}

config::PovrayConfig with_vistype(int id, const std::string& texture, const std::string& interior = "") {
  config::PovrayConfig cfg;
  config::VisType vt;
  vt.id = id;
  vt.texture = texture;
  vt.interior = interior;
  cfg.vistypes[id] = vt;
  return cfg;
}

config::CellFlagSpec flag_with(std::optional<int> vistype, bool wireframe = false) {
  config::CellFlagSpec f;
  f.value = 256;
  f.povvistype = vistype;
  f.wireframe = wireframe;
  return f;
}

TEST(CellFieldOpacity, MergesOnlyWhereThePictureCannotChange) {
  EXPECT_TRUE(cellflag_opaque({}, flag_with(std::nullopt)));  // the default grey
  EXPECT_TRUE(cellflag_opaque({}, flag_with(8)));             // undefined: the default grey too
  EXPECT_TRUE(cellflag_opaque(with_vistype(8, "pigment { rgb <1,0,0> }"), flag_with(8)));
  EXPECT_FALSE(cellflag_opaque(with_vistype(8, "pigment{ rgbt 0.9 }"), flag_with(8)));
  EXPECT_FALSE(cellflag_opaque(with_vistype(8, "pigment{ color rgb 1 filter 0.5 }"), flag_with(8)));
  EXPECT_FALSE(cellflag_opaque(with_vistype(8, "DMFWood6"), flag_with(8)));  // by name: unknown
  EXPECT_FALSE(cellflag_opaque(with_vistype(8, "pigment { rgb 1 }", "ior 1.3"), flag_with(8)));
  config::PovrayConfig photons = with_vistype(8, "pigment { rgb 1 }");
  photons.vistypes[8].photons = config::Photons{};
  EXPECT_FALSE(cellflag_opaque(photons, flag_with(8)));

  config::CellFieldSpec cf;
  cf.flags = {flag_with(std::nullopt, true)};
  const auto o = cell_build_options({}, cf, 0);
  EXPECT_TRUE(o.merge && o.cull_hidden && o.wireframe);
  cf.merge = false;
  EXPECT_FALSE(cell_build_options({}, cf, 0).merge);
  EXPECT_FALSE(cell_build_options({}, cf, 0).cull_hidden);
}

// --- rendered by the real POV-Ray -------------------------------------------------------------------------

// A scene of one CellField flag: the declarations and objects, a camera looking at the box from above
// at an angle, two lights (shadows included).
void write_scene(const std::string& dir, const config::PovrayConfig& cfg, const config::CellFieldSpec& cf,
                 const std::vector<std::uint8_t>& m, std::optional<CellBuildOptions> force = std::nullopt) {
  const CellGeometry g =
      build_cell_geometry(m.data(), cf.box, force ? *force : cell_build_options(cfg, cf, 0));
  const auto s = cf.box.size();
  std::string t = "#version 3.7;\nglobal_settings { assumed_gamma 1.0 }\n";
  t += "background { rgb <0.2, 0.3, 0.5> }\n";
  t += "camera { location <" + std::to_string(-0.4 * s[0]) + ", " + std::to_string(1.6 * s[2] + s[1]) + ", " +
       std::to_string(-0.5 * s[1]) + "> look_at <" + std::to_string(0.5 * s[0]) + ", " +
       std::to_string(0.3 * s[2]) + ", " + std::to_string(0.5 * s[1]) + "> }\n";
  t += "light_source { <-100, 300, -200> color rgb 1 }\nlight_source { <300, 100, -50> color rgb 0.5 }\n";
  t += cellfield_declarations(cfg, cf);
  t += cellfield_frame_inc(cf, 0, g, m.data(), cf.box);
  write_text_atomic(dir, "scene.pov", t);
}

test::Image render(const std::string& dir) {
  const auto r = test::run_povray(dir, "+Iscene.pov +Oout.ppm +FP +W160 +H120 -A");
  EXPECT_EQ(r.exit_code, 0) << r.log;
  return test::read_ppm(dir + "/out.ppm");
}

double psnr(const test::Image& a, const test::Image& b) {
  EXPECT_EQ(a.rgb.size(), b.rgb.size());
  double se = 0;
  for (std::size_t i = 0; i < a.rgb.size() && i < b.rgb.size(); ++i) {
    const double d = double(a.rgb[i]) - double(b.rgb[i]);
    se += d * d;
  }
  if (se == 0) return INFINITY;
  return 10 * std::log10(255.0 * 255.0 / (se / double(a.rgb.size())));
}

std::size_t differing_pixels(const test::Image& a, const test::Image& b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i + 2 < a.rgb.size() && i + 2 < b.rgb.size(); i += 3)
    n += a.rgb[i] != b.rgb[i] || a.rgb[i + 1] != b.rgb[i + 1] || a.rgb[i + 2] != b.rgb[i + 2];
  return n;
}

// Renders the flag merged and with one box per cell; the pictures must be the same. Boxes of a merged
// scene meet where per-cell boxes did and share their faces' planes, so rays hit the same surfaces; only
// a ray grazing an edge exactly may pick another of two coincident faces (same texture and normal), hence
// PSNR >= 40 dB rather than identity is the requirement (the test reports which it was).
void expect_same_picture(const config::PovrayConfig& cfg, config::CellFieldSpec cf,
                         const std::vector<std::uint8_t>& m, const std::string& what) {
  TempDir merged_dir, cells_dir;
  cf.merge = true;
  write_scene(merged_dir.path(), cfg, cf, m);
  cf.merge = false;
  write_scene(cells_dir.path(), cfg, cf, m);
  const test::Image a = render(merged_dir.path()), b = render(cells_dir.path());
  ASSERT_EQ(a.width, 160);
  ASSERT_EQ(b.width, 160);
  // The scene is not empty: the cells cover a good part of the picture (not the background colour).
  std::size_t background = 0;
  for (std::size_t i = 0; i + 2 < a.rgb.size(); i += 3)
    background += std::abs(a.rgb[i] - 0.2 * 255) <= 2 && std::abs(a.rgb[i + 2] - 0.5 * 255) <= 2;
  EXPECT_LT(background, a.rgb.size() / 3 * 9 / 10) << what << ": almost only background";
  const double p = psnr(a, b);
  std::cout << what << ": " << differing_pixels(a, b) << " of " << a.rgb.size() / 3 << " pixels differ, PSNR "
            << p << " dB\n";
  EXPECT_GE(p, 40.0) << what;
}

config::CellFieldSpec cellfield(const config::CellBox& box, std::optional<int> vistype,
                                bool wireframe = false) {
  config::CellFieldSpec cf;
  cf.box = box;
  cf.flags = {flag_with(vistype, wireframe)};
  return cf;
}

TEST(CellFieldRender, Random40PercentMergedLooksLikeOneBoxPerCell) {
  const auto b = make_box({1, 1, 1}, {24, 24, 12});
  expect_same_picture({}, cellfield(b, std::nullopt), porous_mask(b, 0.4, 3, 5), "porous 40 %");
  expect_same_picture({}, cellfield(b, std::nullopt), random_mask(b, 0.4, 9), "random 40 %");
}

TEST(CellFieldRender, SparseObstaclesMergedLookLikeOneBoxPerCell) {
  const auto b = make_box({1, 1, 1}, {30, 30, 10});
  std::vector<std::uint8_t> m(std::size_t(b.cells()), 0);
  auto block = [&](std::array<int, 3> lo, std::array<int, 3> hi) {
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) m[index(b, x, y, z)] = 1;
  };
  block({3, 4, 1}, {8, 9, 6});
  block({15, 12, 2}, {17, 25, 4});
  block({22, 3, 1}, {28, 6, 10});
  const config::PovrayConfig red = with_vistype(8, "pigment { rgb <0.8, 0.2, 0.1> } finish { phong 0.5 }");
  expect_same_picture(red, cellfield(b, 8), m, "sparse obstacles");
  expect_same_picture(red, cellfield(b, 8, true), m, "sparse obstacles with wireframe");
}

TEST(CellFieldRender, AnEnclosedBlockIsItsHullAndLooksTheSame) {
  const auto b = make_box({1, 1, 1}, {16, 16, 10});
  std::vector<std::uint8_t> m(std::size_t(b.cells()), 0);
  for (int z = 3; z <= 8; ++z)
    for (int y = 3; y <= 14; ++y)
      for (int x = 3; x <= 14; ++x) m[index(b, x, y, z)] = 1;
  const CellGeometry g = build_cell_geometry(m.data(), b, {true, true, false});
  EXPECT_EQ(g.boxes.size(), 1u);
  expect_same_picture({}, cellfield(b, std::nullopt), m, "enclosed block");
}

TEST(CellFieldRender, TransparentVisTypesKeepEveryCellFace) {
  // A transparent texture shows the faces between cells: merging would change the picture, so the builder
  // keeps one box per cell (and the picture is that of the report's scene by construction).
  const auto b = make_box({1, 1, 1}, {12, 12, 6});
  const auto m = porous_mask(b, 0.4, 2.5, 4);
  const config::PovrayConfig glass = with_vistype(3, "pigment{ rgbf <0.5, 0.8, 1, 0.9> }");
  const auto cf = cellfield(b, 3);
  const CellBuildOptions o = cell_build_options(glass, cf, 0);
  EXPECT_FALSE(o.merge);
  EXPECT_FALSE(o.cull_hidden);
  std::size_t selected = 0;
  for (auto c : m) selected += c;
  EXPECT_EQ(build_cell_geometry(m.data(), b, o).boxes.size(), selected);
  expect_same_picture(glass, cf, m, "transparent");

  // And merging would have changed it (the inner faces filter the light too): the reason for the rule.
  // A solid block of glass: one box merged, 6x6x4 boxes with every inner face per cell.
  std::vector<std::uint8_t> block(m.size(), 0);
  for (int z = 2; z <= 5; ++z)
    for (int y = 4; y <= 9; ++y)
      for (int x = 4; x <= 9; ++x) block[index(b, x, y, z)] = 1;
  TempDir merged, cells;
  write_scene(merged.path(), glass, cf, block, CellBuildOptions{true, true, false});
  write_scene(cells.path(), glass, cf, block, CellBuildOptions{false, false, false});
  EXPECT_LT(psnr(render(merged.path()), render(cells.path())), 40.0);
}

TEST(CellFieldSdl, SectionSelectsTheFramesIncludeByTimestep) {
  config::PovrayConfig cfg = with_vistype(8, "pigment { rgb 1 }");
  config::CellFieldSpec cf = cellfield(make_box({1, 1, 1}, {4, 4, 4}), 8, true);
  cf.id = 2;
  cfg.cellfields = {cf};
  const std::string s = cellfields_section(cfg);
  EXPECT_NE(s.find("#include concat(\"dat/CellField2_\", str(timestep,0,0), \".inc\")"), std::string::npos)
      << s;
  EXPECT_NE(s.find("#macro cellfield2_flag0_look()"), std::string::npos) << s;
  EXPECT_NE(s.find("#declare cellfield2_wire_radius = 0.05;"), std::string::npos) << s;
  EXPECT_EQ(cellfield_frame_inc_path(2, 7), "dat/CellField2_7.inc");
  EXPECT_EQ(cellfield_rank_inc_path(2, 3, 7), "dat/3/CellField2_7.inc");
  // One cell: its box in POV-Ray <x,z,y>, cell i covering [i-1, i].
  const auto b = make_box({2, 3, 4}, {2, 3, 4});
  const std::vector<std::uint8_t> m{1};
  const CellGeometry g = build_cell_geometry(m.data(), b, {});
  const std::string inc = cellfield_frame_inc(cf, 0, g, m.data(), b);
  EXPECT_NE(inc.find("box{<1,3,2>,<2,4,3>}"), std::string::npos) << inc;
  EXPECT_NE(inc.find("cylinder{<1,3,2>,<2,3,2>,cellfield2_wire_radius}"), std::string::npos) << inc;
}

}  // namespace
}  // namespace povstream::scene
