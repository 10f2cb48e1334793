// Conformance with the report's own listings (POVSTREAM_SHARED_DIR/seed/listings): every .prm parses,
// every povray block loads on a 50x50x50 domain, and the results match what the report states.
// The listings are not part of the repository: without them these tests are skipped, and
// fixtures_test.cpp covers the same constructs with the project's own files.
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

const fs::path kListings = fs::path(POVSTREAM_SHARED_DIR) / "seed" / "listings";

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

ParameterFile listing(const std::string& name) {
  return ParameterFile::load((kListings / name).string());
}
PovrayConfig povray_of(const std::string& name) {
  return load_povray(listing(name), cube(50));
}

// Skips the test when the listings are absent.
class Listings : public ::testing::Test {
 protected:
  void SetUp() override {
    std::error_code ec;
    if (!fs::is_directory(kListings, ec))
      GTEST_SKIP() << "the report's listings are not available at " << kListings.string()
                   << " (set POVSTREAM_SHARED_DIR to the directory holding seed/listings to run this "
                      "conformance test)";
  }
};

std::vector<fs::path> prm_files() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(kListings))
    if (e.path().extension() == ".prm") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// Iterates the directory, so a listing added later is covered without touching this test.
TEST_F(Listings, EveryPrmParsesAndEveryPovrayBlockLoads) {
  const auto files = prm_files();
  ASSERT_GE(files.size(), 7u) << "seed listings not found in " << kListings;
  for (const fs::path& p : files) {
    SCOPED_TRACE(p.filename().string());
    ParameterFile f = ParameterFile::parse("", "");
    ASSERT_NO_THROW(f = ParameterFile::load(p.string()));
    EXPECT_FALSE(f.root().blocks.empty());
    if (p.filename() == "listing10-cellfield.prm") {
      // A fragment: its flags use vis types 8 and 16, which the listing does not define (see below).
      EXPECT_NE(error_of([&] { load_povray(f, cube(50)); }).message().find("povvistype 8 is not defined"),
                std::string::npos);
    } else if (f.root().find_block("povray")) {
      EXPECT_NO_THROW(load_povray(f, cube(50)));
    } else {
      EXPECT_THROW(load_povray(f, cube(50)), ConfigError);
    }
  }
}

TEST_F(Listings, Listing01PovrayBlockCameraLightsResources) {
  const auto c = povray_of("listing01-povray-block.prm");
  EXPECT_EQ(c.spacing, 10);
  EXPECT_EQ(c.filename, "/simdata/povray");
  ASSERT_EQ(c.cameras.size(), 1u);
  const Camera& cam = c.cameras[0];
  EXPECT_EQ(cam.id, 0);
  EXPECT_EQ(cam.position, (Vec3{-25, -25, 75}));
  EXPECT_EQ(cam.look_at, (Vec3{25, 25, 25}));
  ASSERT_EQ(cam.point_lights.size(), 1u);
  EXPECT_EQ(cam.point_lights[0].position, (Vec3{-25, -25, 75}));
  EXPECT_EQ(cam.point_lights[0].color, (Vec3{1, 1, 1}));
  ASSERT_EQ(cam.area_lights.size(), 1u);
  const AreaLight& a = cam.area_lights[0];
  EXPECT_EQ(a.position, (Vec3{10, 1, 40}));
  EXPECT_EQ(a.lowerleft, (Vec3{15, 0, 0}));
  EXPECT_EQ(a.topright, (Vec3{0, 0, 15}));
  EXPECT_EQ(a.sample_x, 1);
  EXPECT_EQ(a.sample_y, 1);
  EXPECT_DOUBLE_EQ(*a.fade_distance, 120);
  EXPECT_DOUBLE_EQ(*a.fade_power, 1);
  ASSERT_EQ(c.resources.size(), 2u);
  EXPECT_EQ(c.resources[0].file, "textures.inc");
  EXPECT_TRUE(c.resources[0].standard);
  EXPECT_EQ(c.resources[0].index, -1);
  EXPECT_EQ(c.resources[1].file, "examples/povray/resources/Textures.dat");
  EXPECT_FALSE(c.resources[1].standard);
  EXPECT_EQ(c.resources[1].index, 0);
  EXPECT_TRUE(c.warnings.empty());
}

TEST_F(Listings, Listing02VisTypes) {
  const auto c = povray_of("listing02-povvistype.prm");
  ASSERT_EQ(c.vistypes.size(), 2u);
  const VisType& v = c.vistypes.at(1);
  EXPECT_EQ(v.texture, "DMFWood6");
  EXPECT_EQ(v.interior, "MineralOilInt");
  EXPECT_EQ(v.macro, "DensityInterior");
  EXPECT_TRUE(v.hollow && v.no_shadow && v.track && v.force);
  ASSERT_TRUE(v.photons.has_value());
  EXPECT_TRUE(v.photons->collect && v.photons->target && v.photons->reflection && v.photons->refraction);
  const VisType& t = c.vistypes.at(3);
  EXPECT_EQ(t.texture, "pigment{ rgbt 0.9 }");  // inline POV-Ray text, verbatim
  EXPECT_FALSE(t.hollow || t.no_shadow || t.track || t.force);
  EXPECT_FALSE(t.photons.has_value());
}

// Listing 3 is an object block alone; a real parameter file has it next to a povray block defining the
// PovVisType it names, so it is checked together with one.
TEST_F(Listings, Listing03ObjectBlockExpressions) {
  const auto alone = listing("listing03-object-block.prm");
  EXPECT_THROW(load_povray(alone, cube(50)), ConfigError);  // no povray block
  const auto f = ParameterFile::parse(read(kListings / "listing03-object-block.prm") +
                                          "\npovray { PovVisType { id 1; texture DMFWood6; } }\n",
                                      "listing03-with-povray.prm");
  const auto c = load_povray(f, cube(50));
  EXPECT_TRUE(c.warnings.empty());
  const Block* sphere = f.root().find_block("inner")->find_block("sphere");
  ASSERT_NE(sphere, nullptr);
  EXPECT_EQ(eval_integer(sphere->find_key("id")->value, cube(50)), 1);
  EXPECT_EQ(eval_vector(sphere->find_key("position")->value, cube(50), true), (Vec3{25, 25, 25}));
  EXPECT_DOUBLE_EQ(eval_number(sphere->find_key("radius")->value, cube(50), true), 6.25);
  EXPECT_EQ(eval_integer(sphere->find_key("povvistype")->value, cube(50)), 1);
  EXPECT_EQ(c.vistypes.count(1), 1u);
  EXPECT_EQ(sphere->find_block("material")->find_key("material")->value.text, "myMaterial");
}

TEST_F(Listings, Listing04DensFieldMatchesListing06) {
  const auto c = povray_of("listing04-densfield-velocity.prm");
  ASSERT_EQ(c.densfields.size(), 1u);
  const DensFieldSpec& d = c.densfields[0];
  EXPECT_EQ(d.id, 0);
  EXPECT_EQ(d.field, "FIELD_VELOCITY");
  EXPECT_EQ(d.box, (CellBox{{1, 1, 25}, {50, 50, 25}}));
  EXPECT_EQ(d.box.str(), "<1,1,25> to <50,50,25>");
  // ... which is what the original module wrote (listing 6).
  EXPECT_NE(
      read(kListings / "listing06-expected-globals-densfield0.inc").find("densfield 0 from " + d.box.str()),
      std::string::npos);
  EXPECT_DOUBLE_EQ(d.range_lo, 0.0);
  EXPECT_DOUBLE_EQ(d.range_hi, 0.017);
  EXPECT_EQ(d.precision, 1);
  ASSERT_TRUE(d.povvistype.has_value());
  EXPECT_EQ(*d.povvistype, 5);
  const VisType& v = c.vistypes.at(5);
  EXPECT_EQ(v.texture, "pigment{ rgbt 0.9 }");
  EXPECT_EQ(v.macro, "BlendedDensityInterior");
  EXPECT_TRUE(v.hollow && v.no_shadow);
  ASSERT_EQ(c.resources.size(), 1u);
  EXPECT_EQ(c.resources[0].file, "Densities.dat");
  EXPECT_EQ(c.resources[0].index, 0);
  EXPECT_EQ(c.fields(), (std::set<std::string>{"FIELD_VELOCITY"}));
}

TEST_F(Listings, Listing07DensFieldMatchesListing08) {
  const auto c = povray_of("listing07-densfield-density.prm");
  ASSERT_EQ(c.densfields.size(), 1u);
  const DensFieldSpec& d = c.densfields[0];
  EXPECT_EQ(d.field, "FIELD_DENS");
  EXPECT_EQ(d.box, (CellBox{{10, 10, 1}, {40, 25, 50}}));
  EXPECT_EQ(d.box.str(), "<10,10,1> to <40,25,50>");
  EXPECT_DOUBLE_EQ(d.range_lo, 0.98);
  EXPECT_DOUBLE_EQ(d.range_hi, 1.02);
  EXPECT_EQ(d.precision, 4);
  EXPECT_EQ(c.vistypes.at(6).texture, "pigment{ rgbt 1.0 }");
}

// The report adds listing 7 to the povray block of listing 4; there the second DensField is number 1.
TEST_F(Listings, Listing07AddedToListing04IsDensField1) {
  std::string base = read(kListings / "listing04-densfield-velocity.prm");
  const std::string extra = read(kListings / "listing07-densfield-density.prm");
  const std::size_t open = extra.find('{', extra.find("povray"));
  const std::string inner = extra.substr(open + 1, extra.rfind('}') - open - 1);
  base.insert(base.rfind('}'), inner);
  const auto c = load_povray(ParameterFile::parse(base, "combined.prm"), cube(50));
  ASSERT_EQ(c.densfields.size(), 2u);
  EXPECT_EQ(c.densfields[1].id, 1);
  EXPECT_EQ(c.densfields[1].field, "FIELD_DENS");
  const std::string expected = read(kListings / "listing08-expected-globals-densfield1.inc");
  EXPECT_NE(expected.find("densfield 1 from " + c.densfields[1].box.str()), std::string::npos);
  EXPECT_EQ(c.fields(), (std::set<std::string>{"FIELD_DENS", "FIELD_VELOCITY"}));
  EXPECT_EQ(c.vistypes.size(), 2u);
}

// Listing 10 refers to vis types 8 and 16 that the report defines elsewhere: alone it is refused at the
// first reference; with the two PovVisType blocks added it is a CellField over the whole domain.
TEST_F(Listings, Listing10CellField) {
  const auto e = error_of([] { povray_of("listing10-cellfield.prm"); });
  EXPECT_EQ(e.where().line, 10) << e.what();
  EXPECT_NE(e.message().find("povvistype 8 is not defined by any PovVisType block (none defined)"),
            std::string::npos)
      << e.what();
  std::string text = read(kListings / "listing10-cellfield.prm");
  text.insert(text.rfind('}'), "PovVisType { id 8; texture T8; }\nPovVisType { id 16; texture T16; }\n");
  const auto c = load_povray(ParameterFile::parse(text, "listing10.prm"), cube(50));
  ASSERT_EQ(c.cellfields.size(), 1u);
  const CellFieldSpec& cf = c.cellfields[0];
  EXPECT_EQ(cf.id, 0);
  EXPECT_EQ(cf.box, (CellBox{{1, 1, 1}, {50, 50, 50}}));
  EXPECT_EQ(cf.field, "FLAG_FIELD");
  EXPECT_TRUE(cf.merge);
  ASSERT_EQ(cf.flags.size(), 2u);
  EXPECT_EQ(cf.flags[0].value, 256u);
  EXPECT_EQ(cf.flags[0].povvistype, 8);
  EXPECT_FALSE(cf.flags[0].wireframe);
  EXPECT_EQ(cf.flags[1].value, 512u);
  EXPECT_EQ(cf.flags[1].povvistype, 16);
  EXPECT_TRUE(cf.flags[1].wireframe);
  EXPECT_TRUE(c.warnings.empty());
}

TEST_F(Listings, Listing12FreesurfaceBlockIsTyped) {
  const auto f = listing("listing12-freesurface.prm");
  ASSERT_NE(f.root().find_block("freesurface"), nullptr);
  EXPECT_EQ(f.root().find_block("freesurface")->find_key("smoothsurface")->value.text, "0.5");
  const auto c = load_povray(f, cube(50));
  EXPECT_TRUE(c.warnings.empty());
  const VisType& v = c.vistypes.at(2);
  EXPECT_EQ(v.texture, "FreeSurface");
  EXPECT_EQ(v.interior, "WaterInt");
  ASSERT_TRUE(v.photons.has_value());
  EXPECT_FALSE(v.photons->collect);  // commented out in the listing
  EXPECT_TRUE(v.photons->target && v.photons->reflection && v.photons->refraction);
  ASSERT_TRUE(c.freesurface.has_value());
  EXPECT_EQ(c.freesurface->povvistype, 2);
  EXPECT_EQ(c.freesurface->smoothsurface, 0.5);
}

// Robustness: every one-character deletion from a listing either still loads or fails with a
// ConfigError placed inside the file (no crash, no other exception, no place outside the text).
TEST_F(Listings, EveryDeletionGivesALoadOrAPlacedError) {
  const std::string text = read(kListings / "listing04-densfield-velocity.prm");
  const int lines = static_cast<int>(std::count(text.begin(), text.end(), '\n')) + 1;
  int errors = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const std::string broken = text.substr(0, i) + text.substr(i + 1);
    try {
      load_povray(ParameterFile::parse(broken, "broken.prm"), cube(50));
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

// The `povstream check` summary of listings 1 and 4, as the report writes them.
bool has_line(const std::string& text, const std::string& line) {
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);)
    if (l == line) return true;
  return false;
}

std::string describe_listing(const std::string& name) {
  const auto f = listing(name);
  return describe(f, load_povray(f, cube(50)), cube(50));
}

TEST_F(Listings, DescribeListing04) {
  const std::string s = describe_listing("listing04-densfield-velocity.prm");
  EXPECT_TRUE(has_line(s, "  blocks       povray  line 2")) << s;
  EXPECT_TRUE(has_line(s, "DensField 0 (line 3)")) << s;
  EXPECT_TRUE(has_line(s, "  cells        <1,1,25> to <50,50,25>   50 x 50 x 1 = 2500 cells")) << s;
  EXPECT_TRUE(has_line(s, "  range        0..0.017")) << s;
  EXPECT_TRUE(has_line(s, "PovVisType 5 (line 15)")) << s;
  EXPECT_TRUE(has_line(s, "  Densities.dat  user file -> res/resource0.inc    line 23")) << s;
}

TEST_F(Listings, DescribeListing01) {
  const std::string s = describe_listing("listing01-povray-block.prm");
  EXPECT_TRUE(has_line(s, "camera 0 (line 6) -> Cam0.pov")) << s;
  EXPECT_TRUE(
      has_line(s, "  \"textures.inc\"                          POV-Ray standard include          line 27"))
      << s;
}

// Listing 4's resource sits beside it; listing 1's user file (examples/povray/resources/Textures.dat)
// is the report's example path, absent here, which `check` reports at its block.
TEST_F(Listings, ResourcesAreLookedUpBesideTheListing) {
  const std::string l4 = (kListings / "listing04-densfield-velocity.prm").string();
  auto c4 = load_povray(listing("listing04-densfield-velocity.prm"), cube(50));
  check_resources(c4, l4, PovrayLibraryPath{});
  EXPECT_EQ(c4.resources[0].lookup, "found: " + (kListings / "Densities.dat").string());
  auto c1 = load_povray(listing("listing01-povray-block.prm"), cube(50));
  const auto e =
      error_of([&] { check_resources(c1, (kListings / "listing01-povray-block.prm").string(), {}); });
  EXPECT_EQ(at(e), "30:4");
}

}  // namespace
}  // namespace povstream::config::test
