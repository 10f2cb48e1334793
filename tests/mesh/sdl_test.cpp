// The mesh2 text: its layout, POV-Ray's <x, z, y>, the modifiers' place; and the real POV-Ray parsing it
// with an interior and answering inside() correctly.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "check.hpp"
#include "fields.hpp"

namespace povstream::mesh {
namespace {

namespace fs = std::filesystem;
using test::view;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path scratch(const std::string& name) {
  const auto dir = fs::temp_directory_path() / ("povstream_mesh_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// v with `digits` decimals, trailing zeros (and a bare point) dropped: what the writer is to produce.
std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  std::string s = buf;
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  return s == "-0" ? "0" : s;
}

// The numbers of the text's vertex_vectors or normal_vectors list, as written.
std::vector<std::string> numbers_of(const std::string& text, const std::string& list) {
  const auto begin = text.find(list + " {");
  const auto end = text.find('}', begin);
  std::vector<std::string> out;
  std::string cur;
  bool in = false;
  for (auto i = text.find(",", begin); i < end; ++i) {
    const char c = text[i];
    if (c == '<') in = true, cur.clear();
    else if (in && (c == ',' || c == '>')) {
      out.push_back(cur);
      cur.clear();
      if (c == '>') in = false;
    } else if (in)
      cur += c;
  }
  return out;
}

TEST(Mesh2Sdl, DigitsRoundEveryCoordinateAndNormalToThatManyDecimals) {
  const int n = 12;
  const auto fill = test::sphere_fill({n, n, n}, {6.13, 5.71, 6.02}, 3.7);
  const auto m = extract(view(fill, {n, n, n}), {});
  ASSERT_FALSE(m.empty());
  for (int digits : {1, 2, 3, 4, 6, 9}) {
    const auto text = mesh2_sdl(m, {}, digits);
    const auto v = numbers_of(text, "vertex_vectors");
    const auto nv = numbers_of(text, "normal_vectors");
    ASSERT_EQ(v.size(), 3 * m.vertices.size()) << digits;
    ASSERT_EQ(nv.size(), 3 * m.normals.size()) << digits;
    const int order[3] = {0, 2, 1};  // POV-Ray's <x, z, y>
    // Within half a unit of the last decimal (the product v * 10^digits rounds once more: a value a hair
    // from a half may go either way), at most `digits` decimals, no trailing zero, no "-0".
    const double half = 0.5 * std::pow(10.0, -digits) * (1 + 1e-9);
    auto well_formed = [digits](const std::string& s) {
      const auto point = s.find('.');
      if (s == "-0") return false;
      if (point == std::string::npos) return true;
      return s.size() - point - 1 <= std::size_t(digits) && s.back() != '0' && s.back() != '.';
    };
    for (std::size_t i = 0; i < m.vertices.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const std::string& sv = v[3 * i + k];
        const std::string& sn = nv[3 * i + k];
        EXPECT_TRUE(well_formed(sv)) << sv;
        EXPECT_TRUE(well_formed(sn)) << sn;
        EXPECT_LE(std::abs(std::stod(sv) - m.vertices[i][order[k]]), half) << digits << ": " << sv;
        EXPECT_LE(std::abs(std::stod(sn) - m.normals[i][order[k]]), half) << digits << ": " << sn;
      }
  }
  // Fewer digits, fewer bytes; the default is kDefaultDigits.
  EXPECT_LT(mesh2_sdl(m, {}, 2).size(), mesh2_sdl(m, {}, 6).size());
  EXPECT_EQ(mesh2_sdl(m), mesh2_sdl(m, {}, kDefaultDigits));
  EXPECT_THROW(mesh2_sdl(m, {}, 0), std::invalid_argument);
  EXPECT_THROW(mesh2_sdl(m, {}, kMaxDigits + 1), std::invalid_argument);
}

TEST(Mesh2Sdl, EmptyMeshWritesNothingAtAll) {
  EXPECT_EQ(mesh2_sdl(Mesh{}), "");
  EXPECT_EQ(mesh2_sdl(Mesh{}, "texture { T }"), "");
}

TEST(Mesh2Sdl, DropletLayoutSwapsYAndZAndPlacesModifiersLast) {
  const std::array<int, 3> d{3, 3, 3};
  std::vector<float> v(27, 0.0f);
  v[1 + 3 * (1 + 3 * 1)] = 1.0f;                      // the centre cell, centred at (1.5, 1.5, 1.5)
  const auto m = extract(view(v, d, {1, 5, 9}), {});  // centre at (1.5, 5.5, 9.5)
  const auto text = mesh2_sdl(m, "texture { Water }\ninterior { ior 1.33 }");
  EXPECT_EQ(text.rfind("mesh2 {\n  vertex_vectors {\n    6,\n", 0), 0u) << text;
  EXPECT_NE(text.find("  normal_vectors {\n    6,\n"), std::string::npos);
  EXPECT_NE(text.find("  face_indices {\n    8,\n"), std::string::npos);
  EXPECT_NE(text.find("  inside_vector <0.3119, 0.5417, 0.7806>\n"), std::string::npos);
  EXPECT_NE(text.find("  texture { Water }\ninterior { ior 1.33 }\n}\n"), std::string::npos);
  EXPECT_EQ(text.substr(text.size() - 2), "}\n");
  // The first vertex: solver (x, y, z) written <x, z, y>, kDefaultDigits decimals, one per line.
  const auto& p = m.vertices[0];
  const std::string expect = "<" + fixed(p[0], kDefaultDigits) + "," + fixed(p[2], kDefaultDigits) + "," +
                             fixed(p[1], kDefaultDigits) + ">";
  EXPECT_NE(text.find("    6,\n" + expect + ",\n"), std::string::npos) << expect << "\n" << text;
  // Every vertex is near the droplet, in POV-Ray order: z (solver) about 9.5 second.
  EXPECT_NE(text.find("<1.5,9.5,5>"), std::string::npos) << text;
}

TEST(Mesh2Sdl, InsideVectorIsNotAxisAligned) {
  double len = 0;
  for (double c : kInsideVector) {
    EXPECT_GT(std::abs(c), 0.1);
    len += c * c;
  }
  EXPECT_NEAR(len, 1.0, 1e-3);
  EXPECT_NE(std::abs(kInsideVector[0]), std::abs(kInsideVector[1]));
  EXPECT_NE(std::abs(kInsideVector[1]), std::abs(kInsideVector[2]));
}

TEST(Mesh2Sdl, RealPovRayParsesTheMeshWithAnInteriorAndItsInsideTestWorks) {
  const auto dir = scratch("povray");
  // A sphere of fill levels, centre (10.3, 9.8, 10.1) solver frame, radius 6.5; and a droplet.
  const int n = 20;
  const std::array<double, 3> c{10.3, 9.8, 10.1};
  const auto fill = test::sphere_fill({n, n, n}, c, 6.5);
  const auto m = extract(view(fill, {n, n, n}), {});
  ASSERT_TRUE(test::check(m).closed());
  { std::ofstream(dir / "sphere.inc") << mesh2_sdl(m, "interior { ior 1.33 }"); }
  // Points in POV-Ray coordinates <x, z, y>: inside, just inside, just outside, far outside.
  struct Probe {
    std::array<double, 3> solver;
    bool inside;
  };
  const std::vector<Probe> probes{{{10.3, 9.8, 10.1}, true},
                                  {{10.3 + 5.8, 9.8, 10.1}, true},
                                  {{10.3, 9.8 - 5.8, 10.1}, true},
                                  {{10.3, 9.8, 10.1 + 5.8}, true},
                                  {{10.3 + 7.2, 9.8, 10.1}, false},
                                  {{10.3, 9.8, 10.1 - 7.2}, false},
                                  {{1, 1, 1}, false},
                                  {{10.3, 9.8 + 7.2, 10.1}, false}};
  std::ostringstream pov;
  pov << "#version 3.7;\nglobal_settings { assumed_gamma 1 }\n"
      << "#declare Fluid = object { #include \"sphere.inc\" }\n"
      << "#fopen Out \"inside.txt\" write\n";
  for (const auto& p : probes)
    pov << "#write (Out, inside(Fluid, <" << p.solver[0] << "," << p.solver[2] << "," << p.solver[1]
        << ">), \"\\n\")\n";
  pov << "#fclose Out\n"
      << "camera { location <10, 10, -25> look_at <10, 10, 10> }\n"
      << "light_source { <0, 40, -40> rgb 1 }\n"
      << "object { Fluid pigment { rgbf <0.8, 0.9, 1, 0.8> } finish { specular 0.5 } }\n"
      << "background { rgb <0.2, 0.3, 0.4> }\n";
  std::ofstream(dir / "scene.pov") << pov.str();
  const std::string cmd = "cd '" + dir.string() +
                          "' && '" POVRAY_EXECUTABLE
                          "' +Iscene.pov +Oscene.png +W32 +H24 -D +FN -GA > povray.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / "povray.log");
  EXPECT_TRUE(fs::exists(dir / "scene.png"));
  std::istringstream answers(slurp(dir / "inside.txt"));
  for (const auto& p : probes) {
    double got = -1;
    answers >> got;
    EXPECT_EQ(got, p.inside ? 1.0 : 0.0) << "at " << p.solver[0] << "," << p.solver[1] << "," << p.solver[2];
  }
  fs::remove_all(dir);
}

TEST(Mesh2Sdl, RealPovRayParsesHardCaseMeshes) {
  // Values exactly at the threshold, a droplet at a corner, a one-cell sheet: all parse with an interior.
  const auto dir = scratch("hard");
  const std::array<int, 3> d{10, 9, 8};
  std::vector<float> v(10 * 9 * 8, 0.0f);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = (i % 3 == 0) ? 0.5f : (i % 5 == 0) ? 1.0f : 0.0f;
  v[0] = 1.0f;
  for (int x = 0; x < 10; ++x)
    for (int y = 0; y < 9; ++y) v[x + 10 * (y + 9 * 6)] = 1.0f;
  const auto m = extract(view(v, d), {});
  ASSERT_TRUE(test::check(m).closed()) << test::check(m).str();
  std::ofstream(dir / "hard.inc") << mesh2_sdl(m, "interior { ior 1.33 }");
  std::ofstream(dir / "scene.pov") << "#version 3.7;\nglobal_settings { assumed_gamma 1 }\n"
                                   << "camera { location <5, 20, -15> look_at <5, 4, 4> }\n"
                                   << "light_source { <0, 40, -40> rgb 1 }\n"
                                   << "object { #include \"hard.inc\" pigment { rgb 1 } }\n";
  const std::string cmd = "cd '" + dir.string() +
                          "' && '" POVRAY_EXECUTABLE
                          "' +Iscene.pov +Oscene.png +W32 +H24 -D +FN -GA > povray.log 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / "povray.log");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace povstream::mesh
