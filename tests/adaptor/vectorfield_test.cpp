// VectorField payloads from the adaptor to a recording server: each block ships its cells on the sample
// lattice (every stride-th cell of the box, counted from the box's first cell), 3 components each, in the
// solver's type and layout, boxed in sample indices; a scalar field for a VectorField is refused.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "adaptor_support.hpp"

using namespace povstream::adaptor::test;

namespace {

// x 2..8 every 3rd cell: 2, 5, 8; y 1..6: 1, 4; z 1..4: 1, 4. 12 samples.
const char* const kPrm = R"(
povray {
  VectorField { field FIELD_VELOCITY; x L 2..8; y L 0..6; z L 0..4; stride 3; streamlines { point { at <3,3,3>; } } }
}
)";

struct VectorPayload {
  povstream::wire::Payload p;
  std::string bulk;
  std::vector<double> values() const {
    std::vector<double> v(bulk.size() / sizeof(double));
    std::memcpy(v.data(), bulk.data(), bulk.size());
    return v;
  }
};

std::vector<VectorPayload> vector_payloads(const std::vector<std::vector<std::string>>& msgs) {
  std::vector<VectorPayload> out;
  for (const auto& m : msgs) {
    const auto h = header_of(m[0]);
    if (h.has_payload() && h.payload().kind() == povstream::wire::PAYLOAD_KIND_VECTORFIELD)
      out.push_back({h.payload(), m.size() > 1 ? m[1] : std::string()});
  }
  return out;
}

std::string box_text(const povstream::wire::CellBox& b) {
  return std::to_string(b.xlo()) + "," + std::to_string(b.ylo()) + "," + std::to_string(b.zlo()) + " to " +
         std::to_string(b.xhi()) + "," + std::to_string(b.yhi()) + "," + std::to_string(b.zhi());
}

// The cells of the samples, x fastest: what a box of sample indices lo..hi stands for.
std::vector<double> expected(int xlo, int xhi) {
  std::vector<double> v;
  for (int k : {1, 4})
    for (int j : {1, 4})
      for (int s = xlo; s <= xhi; ++s) {
        const int i = 2 + 3 * (s - 1);
        v.insert(v.end(), {0.1 * i, 0.01 * j, 0.001 * k});
      }
  return v;
}

}  // namespace

TEST(AdaptorVectorField, ShipsTheSampleLatticeOfEachBlockWithItsThreeComponents) {
  FakeServer server;
  TempDir dir;
  auto a = open_cells(dir, server.endpoint(), kPrm);
  EXPECT_TRUE(a->needs_field("FIELD_VELOCITY"));
  Velocity u = moving_velocity();
  // Frame 0: the whole domain in one block. Frame 1: two blocks, x 1..4 (the sample at x 2) and x 5..8
  // (x 5 and 8), the second's data pointing at its own first cell minus the ghost layer.
  ASSERT_TRUE(a->begin_frame(0));
  a->put_field("FIELD_VELOCITY", u.patch());
  a->end_frame();
  ASSERT_TRUE(a->begin_frame(1));
  povstream_patch left = u.patch(), right = u.patch();
  left.hi[0] = 4;
  right.lo[0] = 5;
  right.data = &u.at(0, 5 - 1, 0, 0);
  a->put_field("FIELD_VELOCITY", left);
  a->put_field("FIELD_VELOCITY", right);
  a->end_frame();
  a->close();

  const auto ps = vector_payloads(server.messages());
  ASSERT_EQ(ps.size(), 3u);
  EXPECT_EQ(ps[0].p.frame(), 0u);
  EXPECT_EQ(box_text(ps[0].p.box()), "1,1,1 to 3,2,2");
  EXPECT_EQ(ps[0].p.components(), 3u);
  EXPECT_EQ(ps[0].p.type(), povstream::wire::VALUE_TYPE_FLOAT64);
  EXPECT_EQ(ps[0].values(), expected(1, 3));
  EXPECT_EQ(box_text(ps[1].p.box()), "1,1,1 to 1,2,2");
  EXPECT_EQ(ps[1].p.patch(), 0u);
  EXPECT_EQ(ps[1].values(), expected(1, 1));
  EXPECT_EQ(box_text(ps[2].p.box()), "2,1,1 to 3,2,2");
  EXPECT_EQ(ps[2].p.patch(), 1u);
  EXPECT_EQ(ps[2].values(), expected(2, 3));
}

TEST(AdaptorVectorField, FloatArraysOfStructuresTravelAsFloatAndScalarsAreRefused) {
  FakeServer server;
  TempDir dir;
  auto a = open_cells(dir, server.endpoint(), kPrm);
  // Float, interleaved (x y z of a cell together), no ghost layer.
  std::vector<float> v(3 * 8 * 6 * 4);
  for (std::size_t c = 0; c < v.size(); ++c) v[c] = static_cast<float>(c);
  const int lo[3] = {1, 1, 1}, hi[3] = {8, 6, 4};
  povstream_patch p;
  povstream_patch_contiguous(&p, lo, hi, 0, v.data(), POVSTREAM_FLOAT32, 3, 1);
  ASSERT_TRUE(a->begin_frame(0));
  a->put_field("FIELD_VELOCITY", p);
  povstream_patch scalar;
  povstream_patch_contiguous(&scalar, lo, hi, 0, v.data(), POVSTREAM_FLOAT32, 1, 0);
  try {
    a->put_field("FIELD_VELOCITY", scalar);
    ADD_FAILURE() << "a scalar patch for a VectorField was taken";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(
        std::string(e.what()).find("VectorField 0 shows it, which needs 3 components per cell; the patch "
                                   "has 1"),
        std::string::npos)
        << e.what();
  }
  a->end_frame();
  a->close();
  const auto ps = vector_payloads(server.messages());
  ASSERT_EQ(ps.size(), 1u);
  EXPECT_EQ(ps[0].p.type(), povstream::wire::VALUE_TYPE_FLOAT32);
  ASSERT_EQ(ps[0].bulk.size(), 12 * 3 * sizeof(float));
  std::vector<float> got(12 * 3);
  std::memcpy(got.data(), ps[0].bulk.data(), ps[0].bulk.size());
  // Sample (s, t, r) is cell (2 + 3 (s-1), 1 + 3 (t-1), 1 + 3 (r-1)); its x component is element
  // 3 * cell index (x fastest).
  std::size_t n = 0;
  for (int k : {1, 4})
    for (int j : {1, 4})
      for (int i : {2, 5, 8}) {
        const std::size_t cell = std::size_t((k - 1) * 6 + (j - 1)) * 8 + (i - 1);
        for (int c = 0; c < 3; ++c) EXPECT_EQ(got[n++], static_cast<float>(3 * cell + c)) << i << j << k << c;
      }
}
