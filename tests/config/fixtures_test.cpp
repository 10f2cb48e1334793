// The project's own parameter files (tests/config/fixtures): every construct of the report's listings —
// the povray block, PovVisType, an object block, velocity and density DensFields, CellField, the free
// surface, resources and Densities.dat — parsed, typed and resolved. These need nothing outside the
// repository; listings_test.cpp checks the report's listings themselves when they are available.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "povstream/config/povray_config.hpp"
#include "povstream/config/resources.hpp"
#include "test_support.hpp"

namespace povstream::config::test {
namespace {

namespace fs = std::filesystem;

const fs::path kFixtures = POVSTREAM_CONFIG_FIXTURES;

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

ParameterFile fixture(const std::string& name) {
  return ParameterFile::load((kFixtures / name).string());
}

// The domain as `povstream check` finds it: the solver's block, else 50 x 50 x 50.
Domain domain_of(const ParameterFile& f) {
  if (auto d = find_domain(f)) return *d;
  return cube(50);
}

PovrayConfig povray_of(const std::string& name) {
  const auto f = fixture(name);
  return load_povray(f, domain_of(f));
}

std::vector<fs::path> prm_files() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(kFixtures))
    if (e.path().extension() == ".prm") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(Fixtures, EveryFileLoadsAndEveryResourceIsFound) {
  const auto files = prm_files();
  ASSERT_GE(files.size(), 8u) << "fixtures not found in " << kFixtures;
  for (const fs::path& p : files) {
    SCOPED_TRACE(p.filename().string());
    const auto f = ParameterFile::load(p.string());
    PovrayConfig c;
    ASSERT_NO_THROW(c = load_povray(f, domain_of(f)));
    // Looked up as the adaptor does, from another working directory than the fixtures'.
    EXPECT_NO_THROW(check_resources(c, p.string(), PovrayLibraryPath{}));
    for (const Resource& r : c.resources)
      EXPECT_TRUE(r.lookup.rfind(r.standard ? "not looked up" : "found: ", 0) == 0) << r.lookup;
  }
}

TEST(Fixtures, PovrayBlockCameraLightsResources) {
  const auto f = fixture("povray-block.prm");
  const Domain d = domain_of(f);
  EXPECT_EQ(d.cells, (std::array<int, 3>{60, 40, 30}));
  const auto c = load_povray(f, d);
  EXPECT_EQ(c.spacing, 20);
  EXPECT_EQ(c.filename, "/scratch/run1/pov");
  ASSERT_EQ(c.cameras.size(), 1u);
  const Camera& cam = c.cameras[0];
  EXPECT_EQ(cam.position, (Vec3{-30, -20, 60}));
  EXPECT_EQ(cam.look_at, (Vec3{30, 20, 15}));
  EXPECT_EQ(*cam.sky, (Vec3{0, 0, 1}));
  EXPECT_DOUBLE_EQ(*cam.angle, 40);
  ASSERT_EQ(cam.point_lights.size(), 1u);
  EXPECT_EQ(cam.point_lights[0].color, (Vec3{1, 0.9, 0.8}));
  ASSERT_EQ(cam.area_lights.size(), 1u);
  const AreaLight& a = cam.area_lights[0];
  EXPECT_EQ(a.position, (Vec3{10, 2, 45}));
  EXPECT_EQ(a.lowerleft, (Vec3{20, 0, 0}));
  EXPECT_EQ(a.topright, (Vec3{0, 0, 20}));
  EXPECT_EQ(a.sample_x, 3);
  EXPECT_EQ(a.sample_y, 2);
  EXPECT_DOUBLE_EQ(*a.fade_distance, 100);
  EXPECT_DOUBLE_EQ(*a.fade_power, 2);
  ASSERT_EQ(c.resources.size(), 2u);
  EXPECT_EQ(c.resources[0].file, "textures.inc");
  EXPECT_TRUE(c.resources[0].standard);
  EXPECT_EQ(c.resources[1].file, "resources/Woods.inc");
  EXPECT_EQ(c.resources[1].index, 0);
  EXPECT_TRUE(c.warnings.empty());
}

TEST(Fixtures, EveryVisTypeKeyword) {
  const auto c = povray_of("povvistype.prm");
  ASSERT_EQ(c.vistypes.size(), 2u);
  const VisType& v = c.vistypes.at(1);
  EXPECT_EQ(v.texture, "LightWood");
  EXPECT_EQ(v.interior, "GlassInterior");
  EXPECT_EQ(v.macro, "DensityMedia");
  EXPECT_TRUE(v.hollow && v.no_shadow && v.track && v.force);
  ASSERT_TRUE(v.photons.has_value());
  EXPECT_TRUE(v.photons->collect && v.photons->target && v.photons->reflection && v.photons->refraction);
  const VisType& t = c.vistypes.at(4);
  EXPECT_EQ(t.texture, "pigment{ rgbt <0.2,0.4,0.8,0.7> } finish{ phong 0.5 }");
  EXPECT_FALSE(t.hollow || t.no_shadow || t.track || t.force);
  EXPECT_FALSE(t.photons.has_value());
}

// The object block is the solver's; its file's povray block defines the vis type it names.
TEST(Fixtures, ObjectBlockWithThePovrayBlockItRefersTo) {
  const auto f = fixture("object-block.prm");
  const Domain d = cube(40);
  const Block* sphere = f.root().find_block("inner")->find_block("sphere");
  ASSERT_NE(sphere, nullptr);
  EXPECT_EQ(eval_integer(sphere->find_key("id")->value, d), 7);
  EXPECT_EQ(eval_vector(sphere->find_key("position")->value, d, true), (Vec3{20, 20, 10}));
  EXPECT_DOUBLE_EQ(eval_number(sphere->find_key("radius")->value, d, true), 5);
  EXPECT_EQ(sphere->find_block("material")->find_key("material")->value.text, "steel");
  const auto c = load_povray(f, d);
  const long long vis = eval_integer(sphere->find_key("povvistype")->value, d);
  ASSERT_EQ(c.vistypes.count(static_cast<int>(vis)), 1u);
  EXPECT_EQ(c.vistypes.at(3).texture, "pigment{ rgb <0.7,0.7,0.75> }");
  EXPECT_TRUE(c.warnings.empty());
}

TEST(Fixtures, VelocityDensFieldOverASlice) {
  const auto c = povray_of("densfield-velocity.prm");
  ASSERT_EQ(c.densfields.size(), 1u);
  const DensFieldSpec& d = c.densfields[0];
  EXPECT_EQ(d.field, "FIELD_VELOCITY");
  EXPECT_EQ(d.box, (CellBox{{1, 1, 15}, {60, 40, 15}}));
  EXPECT_EQ(d.whole_axis, (std::array<bool, 3>{false, false, false}));
  EXPECT_DOUBLE_EQ(d.range_lo, 0.0);
  EXPECT_DOUBLE_EQ(d.range_hi, 0.05);
  EXPECT_EQ(d.precision, 1);
  EXPECT_EQ(*d.povvistype, 5);
  EXPECT_EQ(c.vistypes.at(5).macro, "BlendedDensityInterior");
  ASSERT_EQ(c.resources.size(), 1u);
  EXPECT_EQ(c.resources[0].file, "Densities.dat");
  EXPECT_NE(read(kFixtures / "Densities.dat").find("#macro BlendedDensityInterior(dens)"), std::string::npos);
  EXPECT_EQ(c.fields(), (std::set<std::string>{"FIELD_VELOCITY"}));
}

TEST(Fixtures, DensityDensFieldWithExpressionsAndAMissingAxis) {
  const auto c = povray_of("densfield-density.prm");  // no solver block: 50 x 50 x 50
  ASSERT_EQ(c.densfields.size(), 1u);
  const DensFieldSpec& d = c.densfields[0];
  EXPECT_EQ(d.field, "FIELD_DENS");
  EXPECT_EQ(d.box, (CellBox{{10, 10, 1}, {40, 25, 50}}));
  EXPECT_EQ(d.whole_axis, (std::array<bool, 3>{false, false, true}));
  EXPECT_DOUBLE_EQ(d.range_lo, 0.98);
  EXPECT_DOUBLE_EQ(d.range_hi, 1.02);
  EXPECT_EQ(d.precision, 4);
  EXPECT_EQ(c.vistypes.at(6).texture, "pigment{ rgbt 1.0 }");
}

TEST(Fixtures, TwoDensFieldsAreNumberedInOrderAndAnAppendedResourceUsesTheSecond) {
  const auto c = povray_of("densfields.prm");
  ASSERT_EQ(c.densfields.size(), 2u);
  EXPECT_EQ(c.densfields[0].id, 0);
  EXPECT_EQ(c.densfields[1].id, 1);
  EXPECT_EQ(c.densfields[1].box, (CellBox{{10, 10, 1}, {50, 20, 30}}));
  EXPECT_EQ(c.densfields[1].precision, 2);
  EXPECT_EQ(c.fields(), (std::set<std::string>{"FIELD_DENS", "FIELD_VELOCITY"}));
  ASSERT_EQ(c.resources.size(), 1u);
  EXPECT_TRUE(c.resources[0].append);
  EXPECT_NE(read(kFixtures / "isosurface.inc").find("FIELD_DENS1(x,y,z)"), std::string::npos);
}

TEST(Fixtures, CellFieldWithTwoFlags) {
  const auto c = povray_of("cellfield.prm");
  EXPECT_TRUE(c.warnings.empty());
  EXPECT_TRUE(c.densfields.empty());
  ASSERT_EQ(c.cellfields.size(), 1u);
  const CellFieldSpec& cf = c.cellfields[0];
  EXPECT_EQ(cf.box.lo[2], 1);
  EXPECT_EQ(cf.box.hi[2], 4);
  ASSERT_EQ(cf.flags.size(), 2u);
  EXPECT_EQ(cf.flags[0].value, 1u);
  EXPECT_EQ(cf.flags[1].value, 4u);
  EXPECT_EQ(cf.flags[1].povvistype, 9);
  EXPECT_TRUE(cf.flags[1].wireframe);
  EXPECT_EQ(c.fields(), (std::set<std::string>{"FLAG_FIELD"}));
}

TEST(Fixtures, FreeSurfaceVisTypeAndTheSolversBlock) {
  const auto f = fixture("freesurface.prm");
  ASSERT_NE(f.root().find_block("freesurface"), nullptr);
  EXPECT_EQ(f.root().find_block("freesurface")->find_key("smoothsurface")->value.text, "0.5");
  const auto c = load_povray(f, cube(50));
  EXPECT_TRUE(c.warnings.empty());
  const VisType& v = c.vistypes.at(2);
  EXPECT_EQ(v.texture, "Water");
  EXPECT_EQ(v.interior, "WaterInterior");
  ASSERT_TRUE(v.photons.has_value());
  EXPECT_FALSE(v.photons->collect);  // commented out
  EXPECT_TRUE(v.photons->target && v.photons->reflection && v.photons->refraction);
  EXPECT_NE(read(kFixtures / "FreeSurface.inc").find("#declare WaterInterior"), std::string::npos);
}

// Robustness: every one-character deletion from a fixture either still loads or fails with a
// ConfigError placed inside the file (no crash, no other exception, no place outside the text).
TEST(Fixtures, EveryDeletionGivesALoadOrAPlacedError) {
  const std::string text = read(kFixtures / "densfield-velocity.prm");
  const int lines = static_cast<int>(std::count(text.begin(), text.end(), '\n')) + 1;
  int errors = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const std::string broken = text.substr(0, i) + text.substr(i + 1);
    try {
      const auto f = ParameterFile::parse(broken, "broken.prm");
      load_povray(f, domain_of(f));
    } catch (const ConfigError& e) {
      ++errors;
      EXPECT_EQ(e.where().file, "broken.prm");
      EXPECT_GE(e.where().line, 1) << "deleting offset " << i << ": " << e.what();
      EXPECT_LE(e.where().line, lines) << "deleting offset " << i << ": " << e.what();
      EXPECT_GE(e.where().column, 1) << "deleting offset " << i << ": " << e.what();
    }
  }
  EXPECT_GT(errors, 20);  // deletions in keys, braces and values must be noticed
}

}  // namespace
}  // namespace povstream::config::test
