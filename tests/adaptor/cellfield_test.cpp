// CellFields: flag patches become selection masks, sent whole only when they change (or every full-mask
// period), for every value type, stride and block, and bad flag patches refused with clear errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "adaptor_support.hpp"
#include "povstream/wire/cell_mask.hpp"

using namespace povstream::adaptor::test;
using namespace std::chrono;

TEST(AdaptorCellField, MasksTravelOnceAndAgainWhenTheyChangeOrEveryFullMaskPeriod) {
  FakeServer server;
  TempDir dir;
  auto a = open_cells(dir, server.endpoint());
  EXPECT_TRUE(a->needs_field("FLAG_FIELD"));
  EXPECT_TRUE(a->needs_field("OTHER"));
  auto fl = channel_flags<std::uint16_t>();
  const int frames = POVSTREAM_FULL_MASK_EVERY + 3;
  for (int step = 0; step < frames; ++step) {
    ASSERT_TRUE(a->begin_frame(step));
    if (step == 2) fl.at(4, 3, 2) = 256;  // one more solid cell (not on y = 6): only flag 0 changes
    a->put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT16));
    a->end_frame();
  }
  a->close();
  EXPECT_EQ(a->stats().frames_delivered, std::uint64_t(frames));
  const auto cells = cell_payloads(server.messages());
  ASSERT_EQ(cells.size(), std::size_t(3 * frames))
      << "three flags of CellField 0 per frame, nothing of OTHER";
  const int lo[3] = {2, 1, 1}, hi[3] = {7, 6, 4};
  std::map<std::uint32_t, std::vector<std::uint64_t>> whole;  // flag -> frames it was sent whole
  std::map<std::uint32_t, std::uint64_t> digest;
  for (const auto& c : cells) {
    EXPECT_EQ(c.p.item(), 0u);
    EXPECT_EQ(c.p.patch(), 0u);
    EXPECT_EQ(c.p.type(), povstream::wire::VALUE_TYPE_UINT8);
    EXPECT_EQ(c.p.components(), 1u);
    EXPECT_EQ(c.p.box().xlo(), 2);
    EXPECT_EQ(c.p.box().xhi(), 7);
    EXPECT_EQ(c.p.box().zhi(), 4);
    EXPECT_TRUE(c.p.encoding() == povstream::wire::ENCODING_RUNS ||
                c.p.encoding() == povstream::wire::ENCODING_BITMASK);
    if (c.p.unchanged()) {
      EXPECT_TRUE(c.bulk.empty());
      EXPECT_EQ(c.p.digest(), digest[c.p.sub()]) << "frame " << c.p.frame();
      continue;
    }
    whole[c.p.sub()].push_back(c.p.frame());
    digest[c.p.sub()] = c.p.digest();
    EXPECT_EQ(c.p.digest(),
              povstream::wire::cell_mask_digest(
                  c.p.encoding(), reinterpret_cast<const std::uint8_t*>(c.bulk.data()), c.bulk.size()));
    // The mask of the flag field as it was in that frame.
    auto then = channel_flags<std::uint16_t>();
    if (c.p.frame() >= 2) then.at(4, 3, 2) = 256;
    const std::uint32_t value = c.p.sub() == 2 ? 512 : c.p.sub() == 1 ? 768 : 256;
    EXPECT_EQ(c.mask(), expected_mask(then, value, lo, hi))
        << "flag " << c.p.sub() << " frame " << c.p.frame();
  }
  const std::uint64_t period = POVSTREAM_FULL_MASK_EVERY;
  EXPECT_EQ(whole[0], (std::vector<std::uint64_t>{0, 2, 2 + period}));
  EXPECT_EQ(whole[1], (std::vector<std::uint64_t>{0, period}));
  EXPECT_EQ(whole[2], (std::vector<std::uint64_t>{0, period}));
  // What travelled: far less than the raw u16 flags of the box per frame.
  EXPECT_LT(a->stats().bytes_sent, std::uint64_t(frames) * 6 * 6 * 4 * 2 / 8);
}

TEST(AdaptorCellField, EveryTypeAndStrideGivesTheSameMasks) {
  std::vector<std::string> masks[3];
  int n = 0;
  for (auto type : {POVSTREAM_UINT8, POVSTREAM_UINT16, POVSTREAM_UINT32}) {
    FakeServer server;
    TempDir dir;
    auto a = open_cells(dir, server.endpoint(), R"(
lbm { domain <8,6,4>; }
povray { close_timeout 5; CellField { flag { value 1; } flag { value 3; } } }
)");
    ASSERT_TRUE(a->begin_frame(0));
    // u8: the flags in an array of structures of 3 bytes; u16 and u32: contiguous.
    if (type == POVSTREAM_UINT8) {
      auto fl = channel_flags<std::uint8_t>(3);  // 256 and 512 do not fit: the low bits stay
      a->put_flags("FLAG_FIELD", fl.patch(type));
    } else if (type == POVSTREAM_UINT16) {
      auto fl = channel_flags<std::uint16_t>();
      a->put_flags("FLAG_FIELD", fl.patch(type));
    } else {
      auto fl = channel_flags<std::uint32_t>();
      a->put_flags("FLAG_FIELD", fl.patch(type));
    }
    a->end_frame();
    a->close();
    for (const auto& c : cell_payloads(server.messages())) {
      const auto m = c.mask();
      masks[n].push_back(std::string(m.begin(), m.end()));
    }
    ++n;
  }
  ASSERT_EQ(masks[0].size(), 2u);
  EXPECT_EQ(masks[0], masks[1]);
  EXPECT_EQ(masks[0], masks[2]);
  auto fl = channel_flags<std::uint32_t>();
  const int lo[3] = {1, 1, 1}, hi[3] = {8, 6, 4};
  const auto fluid = expected_mask(fl, 1, lo, hi), none = expected_mask(fl, 3, lo, hi);
  EXPECT_EQ(masks[0][0], std::string(fluid.begin(), fluid.end()));
  EXPECT_EQ(masks[0][1], std::string(none.begin(), none.end()));  // no cell has both bits 1 and 2
  EXPECT_EQ(std::count(masks[0][1].begin(), masks[0][1].end(), 1), 0);
}

TEST(AdaptorCellField, SeveralBlocksArePatchesOfTheirOwn) {
  FakeServer server;
  TempDir dir;
  auto a = open_cells(dir, server.endpoint());
  auto fl = channel_flags<std::uint32_t>();
  for (int step = 0; step < 2; ++step) {
    ASSERT_TRUE(a->begin_frame(step));
    // Two blocks of the same allocation: x 1..4 and x 5..8 (the CellField covers x 2..7).
    auto left = fl.patch(POVSTREAM_UINT32), right = left;
    left.hi[0] = 4;
    right.lo[0] = 5;
    right.data = &fl.at(4, 0, 0);  // cell (lo - ghost) of the right block in every dimension
    a->put_flags("OTHER", left);   // CellField 1 (z 3..4), all of x
    a->put_flags("FLAG_FIELD", left);
    a->put_flags("FLAG_FIELD", right);
    a->end_frame();
  }
  a->close();
  const auto cells = cell_payloads(server.messages());
  ASSERT_EQ(cells.size(), 2u * (1 + 3 + 3));
  for (const auto& c : cells) {
    if (c.p.item() == 1) {
      EXPECT_EQ(c.p.patch(), 0u);
      EXPECT_EQ(c.p.box().zlo(), 3);
      EXPECT_EQ(c.p.box().xhi(), 4);
      continue;
    }
    const bool is_left = c.p.box().xhi() == 4;
    EXPECT_EQ(c.p.patch(), is_left ? 0u : 1u);
    EXPECT_EQ(c.p.box().xlo(), is_left ? 2 : 5);
    EXPECT_EQ(c.p.box().xhi(), is_left ? 4 : 7);
    EXPECT_EQ(c.p.unchanged(), c.p.frame() == 1);
    if (!c.p.unchanged()) {
      const int lo[3] = {c.p.box().xlo(), 1, 1}, hi[3] = {c.p.box().xhi(), 6, 4};
      EXPECT_EQ(c.mask(), expected_mask(fl, c.p.sub() == 2 ? 512 : c.p.sub() == 1 ? 768 : 256, lo, hi));
    }
  }
}

TEST(AdaptorCellField, RejectsBadFlagPatchesWithClearErrors) {
  TempDir dir;
  auto a = open_cells(dir, unused_endpoint());
  auto fl = channel_flags<std::uint16_t>();
  auto p = fl.patch(POVSTREAM_UINT16);
  auto message = [&](const povstream_patch& q) {
    try {
      a->put_flags("FLAG_FIELD", q);
    } catch (const povstream::AdaptorError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message(p).find("put_flags('FLAG_FIELD') outside a frame"), std::string::npos) << message(p);
  ASSERT_TRUE(a->begin_frame(0));
  auto q = p;
  q.type = POVSTREAM_FLOAT64;
  EXPECT_NE(message(q).find("a flag field has POVSTREAM_UINT8, UINT16 or UINT32 values"), std::string::npos);
  q = p;
  q.components = 3;
  EXPECT_NE(message(q).find("a flag field has 1 component, got 3"), std::string::npos);
  q = p;
  q.type = static_cast<povstream_value_type>(9);
  EXPECT_NE(message(q).find("unknown value type 9"), std::string::npos);
  q = p;
  q.hi[2] = 5;
  EXPECT_NE(message(q).find("not inside the domain"), std::string::npos);
  q = p;
  q.stride_y = 0;
  EXPECT_NE(message(q).find("a stride is 0"), std::string::npos);
  // A flag field is not a field, and a field is not a flag field.
  try {
    a->put_field("FIELD_DENS", p);
    ADD_FAILURE() << "put_field took integer flags";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("flag fields go to put_flags"), std::string::npos) << e.what();
  }
  EXPECT_EQ(message(p), "accepted");
  a->end_frame();
}

// A u8 flag field cannot carry 256 (SOLID): rather than a CellField that never selects a cell, put_flags
// says so, naming the CellField, the value and the type; a u16 field of the same cells is taken.
TEST(AdaptorCellField, AFlagValueWiderThanTheFlagFieldIsAnError) {
  TempDir dir;
  auto a = open_cells(dir, unused_endpoint(), R"(
lbm { domain <8,6,4>; }
povray { close_timeout 1; CellField { flag { value 1; } flag { value SOLID; } } CellField { field WIDE; flag { value 65536; } } }
)");
  ASSERT_TRUE(a->begin_frame(0));
  auto narrow = channel_flags<std::uint8_t>();
  try {
    a->put_flags("FLAG_FIELD", narrow.patch(POVSTREAM_UINT8));
    ADD_FAILURE() << "a u8 flag field was taken for the value 256";
  } catch (const povstream::AdaptorError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("put_flags('FLAG_FIELD'): CellField 0 ("), std::string::npos) << m;
    EXPECT_NE(m.find("cells.prm:3:"), std::string::npos) << m;
    EXPECT_NE(m.find("flag 1 has value SOLID = 256, which needs a u16 or u32 flag field; this one is u8"),
              std::string::npos)
        << m;
  }
  auto wide = channel_flags<std::uint16_t>();
  a->put_flags("FLAG_FIELD", wide.patch(POVSTREAM_UINT16));
  try {
    a->put_flags("WIDE", wide.patch(POVSTREAM_UINT16));
    ADD_FAILURE() << "a u16 flag field was taken for the value 65536";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("CellField 1 ("), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("value 65536, which needs a u32 flag field; this one is u16"),
              std::string::npos)
        << e.what();
  }
  a->end_frame();
}
