// Flag names the solver gives at run time (name_flag): what a name selects, the built-in names without
// them, the errors for names nobody gave, when names are fixed, and resolved bits checked like integers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <functional>
#include <regex>
#include <string>
#include <vector>

#include "adaptor_support.hpp"

using namespace povstream::adaptor::test;
using namespace std::chrono;

namespace {

// waLBerla hands out bits in registration order: NoSlip is 2 in this u8 field. Cells where
// (i + 2j + 3k) % 5 == 0 carry NoSlip, the others Fluid; y = 6 also carries bit 8 (Inflow).
Flags<std::uint8_t> walberla_flags() {
  Flags<std::uint8_t> fl;
  for (int k = 1; k <= 4; ++k)
    for (int j = 1; j <= 6; ++j)
      for (int i = 1; i <= 8; ++i)
        fl.at(i, j, k) = std::uint8_t(((i + 2 * j + 3 * k) % 5 == 0 ? 2 : 1) | (j == 6 ? 8 : 0));
  return fl;
}

const char* kNamedPrm = R"(
lbm { domain <8,6,4>; }
povray { close_timeout 5;
  CellField { x L 2..7; flag { value NOSLIP; } flag { value fluid; } flag { value 9; } flag { value WALL; } }
  CellField { field OTHER; flag { value NOSLIP; } }
}
)";

// What f threw, with the parameter file's directory left out ("cells.prm:4:3").
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const povstream::AdaptorError& e) {
    return std::regex_replace(std::string(e.what()), std::regex("[^ (]*/cells\\.prm"), "cells.prm");
  }
  return "no error";
}

}  // namespace

TEST(AdaptorFlagNames, ANameSelectsTheBitsTheSolverGaveIt) {
  FakeServer server;
  TempDir dir;
  auto a = open_cells(dir, server.endpoint(), kNamedPrm);
  a->name_flag("FLAG_FIELD", "Fluid", 1);
  a->name_flag("FLAG_FIELD", "NoSlip", 2);
  a->name_flag("FLAG_FIELD", "Inflow", 8);
  a->name_flag("FLAG_FIELD", "Wall", 2 | 8);  // a mask of several bits: the cells that have both
  a->name_flag("FLAG_FIELD", "no_slip", 2);   // the same name (canonically) and bits again: nothing changes
  auto fl = walberla_flags();
  auto wide = channel_flags<std::uint16_t>();  // OTHER: no names, so NOSLIP is the built-in 256
  ASSERT_TRUE(a->begin_frame(0));
  a->put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT8));
  a->put_flags("OTHER", wide.patch(POVSTREAM_UINT16));
  a->end_frame();
  a->close();
  const auto cells = cell_payloads(server.messages());
  ASSERT_EQ(cells.size(), 5u);
  const int lo[3] = {2, 1, 1}, hi[3] = {7, 6, 4};
  const std::uint32_t bits[4] = {2, 1, 9, 10};
  for (const auto& c : cells) {
    ASSERT_FALSE(c.p.unchanged());
    if (c.p.item() == 1) {
      const int all_lo[3] = {1, 1, 1}, all_hi[3] = {8, 6, 4};
      EXPECT_EQ(c.mask(), expected_mask(wide, 256, all_lo, all_hi));
      continue;
    }
    const auto m = c.mask();
    EXPECT_EQ(m, expected_mask(fl, bits[c.p.sub()], lo, hi)) << "flag " << c.p.sub();
    EXPECT_GT(std::count(m.begin(), m.end(), 1), 0) << "flag " << c.p.sub() << " selects no cell";
  }
  // Flag 0 is exactly the cells with bit 2 (the NoSlip cells), counted independently.
  int noslip = 0;
  for (int k = 1; k <= 4; ++k)
    for (int j = 1; j <= 6; ++j)
      for (int i = 2; i <= 7; ++i) noslip += (i + 2 * j + 3 * k) % 5 == 0;
  for (const auto& c : cells)
    if (c.p.item() == 0 && c.p.sub() == 0) {
      const auto m = c.mask();
      EXPECT_EQ(std::count(m.begin(), m.end(), 1), noslip);
    }
}

TEST(AdaptorFlagNames, WithoutNamesTheBuiltInValueApplies) {
  TempDir dir;
  auto a = open_cells(dir, unused_endpoint(), R"(
lbm { domain <8,6,4>; }
povray { close_timeout 1;
  CellField { flag { value NOSLIP; } }
}
)");
  auto fl = walberla_flags();
  ASSERT_TRUE(a->begin_frame(0));
  const std::string m = error_of([&] { a->put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(
      m.find("put_flags('FLAG_FIELD'): CellField 0 (cells.prm:4:3) flag 0 has value NOSLIP = 256, which "
             "needs a u16 or u32 flag field; this one is u8"),
      std::string::npos)
      << m;
  auto wide = channel_flags<std::uint16_t>();
  EXPECT_EQ(error_of([&] { a->put_flags("FLAG_FIELD", wide.patch(POVSTREAM_UINT16)); }), "no error");
  a->end_frame();
}

TEST(AdaptorFlagNames, ANameTheSolverDidNotGiveIsAnErrorNamingTheClosest) {
  TempDir dir;
  auto a = open_cells(dir, unused_endpoint(), R"(
lbm { domain <8,6,4>; }
povray { close_timeout 1;
  CellField { flag { value NOSLP; } }
  CellField { field OTHER; flag { value SOLID; } }
  CellField { field THIRD; flag { value GRANITE; } }
}
)");
  a->name_flag("FLAG_FIELD", "Fluid", 1);
  a->name_flag("FLAG_FIELD", "NoSlip", 2);
  a->name_flag("OTHER", "NoSlip", 2);
  auto fl = walberla_flags();
  ASSERT_TRUE(a->begin_frame(0));
  std::string m = error_of([&] { a->put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(
      m.find("put_flags('FLAG_FIELD'): CellField 0 (cells.prm:4:3) flag 0 (cells.prm:4:15) value NOSLP: "
             "the solver named no flag 'NOSLP' in FLAG_FIELD (it named Fluid 1, NoSlip 2); did you mean "
             "'NoSlip'?"),
      std::string::npos)
      << m;
  // Once the solver names a field's flags, the built-in names do not apply to it.
  m = error_of([&] { a->put_flags("OTHER", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(
      m.find("CellField 1 (cells.prm:5:3) flag 0 (cells.prm:5:28) value SOLID: the solver named no flag "
             "'SOLID' in OTHER (it named NoSlip 2)"),
      std::string::npos)
      << m;
  // Neither named by the solver nor built in.
  m = error_of([&] { a->put_flags("THIRD", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(m.find("value GRANITE: 'GRANITE' is no built-in flag name and the solver named no flag of THIRD"),
            std::string::npos)
      << m;
  // A put that failed on a name resolved nothing: the names may still be given, and the next put uses them.
  a->name_flag("THIRD", "Granite", 4);
  EXPECT_EQ(error_of([&] { a->put_flags("THIRD", fl.patch(POVSTREAM_UINT8)); }), "no error");
  a->end_frame();
}

TEST(AdaptorFlagNames, NamesAreFixedAtTheFlagFieldsFirstPut) {
  TempDir dir;
  auto a = open_cells(dir, unused_endpoint(), kNamedPrm);
  EXPECT_NE(error_of([&] { a->name_flag("FLAG_FIELD", "NoSlip", 0); }).find("a flag's bits are never 0"),
            std::string::npos);
  EXPECT_NE(error_of([&] { a->name_flag("FLAG_FIELD", "__", 2); }).find("the flag's name is empty"),
            std::string::npos);
  EXPECT_NE(error_of([&] { a->name_flag("", "NoSlip", 2); }).find("the flag field's name is empty"),
            std::string::npos);
  a->name_flag("FLAG_FIELD", "NoSlip", 2);
  EXPECT_NE(error_of([&] {
              a->name_flag("FLAG_FIELD", "NOSLIP", 4);
            }).find("name_flag('FLAG_FIELD', 'NOSLIP', 4): NoSlip is already 2 in FLAG_FIELD"),
            std::string::npos);
  a->name_flag("FLAG_FIELD", "Fluid", 1);
  a->name_flag("FLAG_FIELD", "Wall", 10);
  auto fl = walberla_flags();
  ASSERT_TRUE(a->begin_frame(0));
  a->put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT8));
  a->end_frame();
  const std::string m = error_of([&] { a->name_flag("FLAG_FIELD", "Inflow", 8); });
  EXPECT_NE(m.find("name_flag('FLAG_FIELD', 'Inflow', 8): the flag field FLAG_FIELD was already put "
                   "(put_flags): name its flags after open and before its first put_flags"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("[povstream adaptor rank 0]"), std::string::npos) << m;
  a->name_flag("OTHER", "NoSlip", 2);   // a field not yet put may still be named
  a->name_flag("UNSEEN", "NoSlip", 2);  // and one no CellField shows
}

TEST(AdaptorFlagNames, ResolvedBitsAreCheckedLikeIntegers) {
  TempDir dir;
  auto a = open_cells(dir, unused_endpoint(), R"(
lbm { domain <8,6,4>; }
povray { close_timeout 1;
  CellField { flag { value NOSLIP; } flag { value 2; } }
  CellField { field WIDE; flag { value HIGH; } }
  CellField { field U8; flag { value BIG; } }
}
)");
  a->name_flag("FLAG_FIELD", "NoSlip", 2);
  a->name_flag("WIDE", "High", std::uint64_t(1) << 40);
  a->name_flag("U8", "Big", 512);
  auto fl = walberla_flags();
  ASSERT_TRUE(a->begin_frame(0));
  std::string m = error_of([&] { a->put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(
      m.find("flag 1 (cells.prm:4:38) value 2 is 2, as is flag 0 (cells.prm:4:15) value NOSLIP: two flags "
             "of a CellField select the same cells"),
      std::string::npos)
      << m;
  m = error_of([&] { a->put_flags("WIDE", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(
      m.find("value HIGH is 1099511627776, which needs a 64-bit (u64) flag field; povstream takes u8, u16 "
             "and u32 flag fields"),
      std::string::npos)
      << m;
  m = error_of([&] { a->put_flags("U8", fl.patch(POVSTREAM_UINT8)); });
  EXPECT_NE(m.find("flag 0 has value BIG = 512, which needs a u16 or u32 flag field; this one is u8"),
            std::string::npos)
      << m;
  a->end_frame();
}
