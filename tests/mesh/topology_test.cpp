// Every case of the table and random fields: one welded, closed, manifold, outward-oriented mesh.
#include <gtest/gtest.h>

#include <random>

#include "check.hpp"

namespace povstream::mesh {
namespace {

using test::check;
using test::view;

TEST(Topology, EveryCubeCaseAloneIsClosedAndOutward) {
  // A 2x2x2 volume is one cube; surrounded by gas every one of the 256 cases must close.
  for (int c = 1; c < 256; ++c) {
    std::vector<float> v(8);
    for (int k = 0; k < 8; ++k) v[k] = (c >> k) & 1 ? 1.0f : 0.0f;
    const auto m = extract(view(v, {2, 2, 2}), {});
    const auto t = check(m);
    EXPECT_TRUE(t.closed()) << "case " << c << ": " << t.str();
    EXPECT_GT(t.volume, 0) << "case " << c;
    EXPECT_EQ(t.euler % 2, 0) << "case " << c;
  }
}

TEST(Topology, EveryCubeCaseWithoutPaddingMeetsItsComplement) {
  // Without the gas layer the single cube's triangles are open; case c and its complement cut the same
  // edges (the same vertices) and enclose opposite sides.
  for (int c = 1; c < 255; ++c) {
    std::vector<float> v(8), w(8);
    for (int k = 0; k < 8; ++k) v[k] = (c >> k) & 1 ? 1.0f : 0.0f, w[k] = 1.0f - v[k];
    ExtractOptions o;
    o.outside_is_gas = false;
    const auto a = extract(view(v, {2, 2, 2}), o), b = extract(view(w, {2, 2, 2}), o);
    EXPECT_EQ(a.vertices, b.vertices) << "case " << c;
    EXPECT_FALSE(a.empty()) << "case " << c;
  }
}

TEST(Topology, RandomBinaryFieldsAreClosed) {
  std::mt19937 rng(11);
  for (double p : {0.2, 0.5, 0.8})
    for (int seed = 0; seed < 20; ++seed) {
      const std::array<int, 3> dims{9, 7, 8};
      std::vector<float> v(9 * 7 * 8);
      std::bernoulli_distribution in(p);
      for (auto& x : v) x = in(rng) ? 1.0f : 0.0f;
      const auto t = check(extract(view(v, dims), {}));
      EXPECT_TRUE(t.closed()) << "p " << p << " seed " << seed << ": " << t.str();
      EXPECT_GT(t.volume, 0);
    }
}

TEST(Topology, RandomSmoothValuesAreClosed) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0, 1);
  for (int seed = 0; seed < 20; ++seed) {
    const std::array<int, 3> dims{11, 6, 9};
    std::vector<double> v(11 * 6 * 9);
    for (auto& x : v) x = u(rng);
    const auto t = check(extract(view(v, dims), {}));
    EXPECT_TRUE(t.closed()) << "seed " << seed << ": " << t.str();
    EXPECT_GT(t.volume, 0);
  }
}

}  // namespace
}  // namespace povstream::mesh
