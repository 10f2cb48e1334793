// put_fill_levels against a real ZeroMQ ROUTER: what travels for a block of fill levels (the liquid mask,
// the band, its values, optionally normals), and that the values outside the band are the defaults the
// server puts back, so every value the mesher reads arrives bitwise.
#include "surface.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>

#include "povstream.pb.h"
#include "povstream/adaptor.hpp"
#include "povstream/test/fake_server.hpp"
#include "povstream/test/temp_dir.hpp"
#include "povstream/wire/cell_mask.hpp"

namespace wire = povstream::wire;

namespace {

constexpr int NX = 16, NY = 12, NZ = 10;

using povstream::test::FakeServer;  // records every message, answers Hello and Bye as the server does
using povstream::test::TempDir;

const char* kPrm = R"(
povray {
  close_timeout 5;
  PovVisType { id 2; texture pigment { rgb <0.3, 0.5, 0.9> }; }
}
freesurface { povvistype 2; smoothsurface 0.5; }
)";

std::unique_ptr<povstream::Adaptor> open(const TempDir& dir, const std::string& endpoint,
                                         const char* text = kPrm) {
  povstream::AdaptorOptions o;
  o.parameter_file = dir.file("fs.prm", text);
  o.domain = {NX, NY, NZ};
  o.endpoint = endpoint;
  return povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
}

// A droplet and a pool: fill levels exactly 0 or 1 except a thin interface, with 1 ghost layer.
template <class T>
struct Fill {
  static constexpr int g = 1, nx = NX + 2, ny = NY + 2, nz = NZ + 2;
  std::vector<T> v = std::vector<T>(std::size_t(nx) * ny * nz, T(7));  // ghosts: garbage
  T& at(int i, int j, int k) { return v[(std::size_t(k + g - 1) * ny + (j + g - 1)) * nx + (i + g - 1)]; }
  Fill() {
    for (int k = 1; k <= NZ; ++k)
      for (int j = 1; j <= NY; ++j)
        for (int i = 1; i <= NX; ++i) {
          const double d = std::sqrt((i - 5.5) * (i - 5.5) + (j - 6.2) * (j - 6.2) + (k - 6.0) * (k - 6.0));
          const double drop = std::clamp(3.1 - d, 0.0, 1.0), pool = std::clamp(3.4 - k, 0.0, 1.0);
          at(i, j, k) = T(std::max(drop, pool));
        }
    at(12, 8, 8) = std::numeric_limits<T>::quiet_NaN();  // far from the surface: travels anyway
    at(14, 6, 7) = T(0.25);                              // a lone wet cell: a tiny droplet (gas side)
  }
  povstream_patch block(int x0, int x1, int components = 1) {
    const int lo[3] = {x0, 1, 1}, hi[3] = {x1, NY, NZ};
    povstream_patch p;
    // The block's cells inside the whole allocation: data is its cell (x0 - g, 1 - g, 1 - g).
    povstream_patch_contiguous(&p, lo, hi, g, v.data() + (x0 - 1),
                               sizeof(T) == 4 ? POVSTREAM_FLOAT32 : POVSTREAM_FLOAT64, components, 1);
    p.stride_y = nx;
    p.stride_z = std::int64_t(nx) * ny;
    return p;
  }
};

// Whether cell (i,j,k) is liquid in the dense field (fill > iso; beyond the domain: gas).
template <class T>
bool liquid(Fill<T>& f, int i, int j, int k) {
  if (i < 1 || j < 1 || k < 1 || i > NX || j > NY || k > NZ) return false;
  return f.at(i, j, k) > T(0.5);
}
// The cells the mesher may read the value of: 5x5x5 neighbourhood holds both sides.
template <class T>
bool mixed(Fill<T>& f, int i, int j, int k, int r) {
  const bool c = liquid(f, i, j, k);
  for (int z = -r; z <= r; ++z)
    for (int y = -r; y <= r; ++y)
      for (int x = -r; x <= r; ++x)
        if (liquid(f, i + x, j + y, k + z) != c) return true;
  return false;
}

struct Part {
  wire::Payload p;
  std::string bulk;
};
std::vector<Part> surface_parts(const std::vector<std::vector<std::string>>& msgs) {
  std::vector<Part> out;
  for (const auto& m : msgs) {
    wire::Header h;
    h.ParseFromString(m[0]);
    if (h.has_payload() && h.payload().kind() == wire::PAYLOAD_KIND_SURFACE)
      out.push_back({h.payload(), m.size() > 1 ? m[1] : ""});
  }
  return out;
}
std::vector<std::uint8_t> mask_of(const Part& part, std::size_t n) {
  std::vector<std::uint8_t> m(n);
  wire::decode_cell_mask(part.p.encoding(), reinterpret_cast<const std::uint8_t*>(part.bulk.data()),
                         part.bulk.size(), n, m.data());
  return m;
}

// Rebuilds the blocks of the frame from what travelled, into a whole-domain volume, as the server does.
template <class T>
std::vector<T> rebuild(const std::vector<Part>& parts, std::vector<float>* normals = nullptr) {
  std::vector<T> vol(std::size_t(NX) * NY * NZ, T(-1));
  if (normals) normals->assign(vol.size() * 3, 0.f);
  std::map<std::uint32_t, std::map<std::uint32_t, const Part*>> by_patch;
  for (const Part& p : parts) by_patch[p.p.patch()][p.p.sub()] = &p;
  for (auto& [patch, subs] : by_patch) {
    const auto& b = subs.at(wire::SURFACE_PART_LIQUID)->p.box();
    const std::size_t n =
        std::size_t(b.xhi() - b.xlo() + 1) * (b.yhi() - b.ylo() + 1) * (b.zhi() - b.zlo() + 1);
    const auto liq = mask_of(*subs.at(wire::SURFACE_PART_LIQUID), n);
    const auto band = mask_of(*subs.at(wire::SURFACE_PART_BAND), n);
    const Part& values = *subs.at(wire::SURFACE_PART_VALUES);
    EXPECT_EQ(values.bulk.size(), values.p.records() * sizeof(T));
    const T* v = reinterpret_cast<const T*>(values.bulk.data());
    std::vector<std::uint8_t> nband;
    const float* nv = nullptr;
    if (normals && subs.count(wire::SURFACE_PART_NORMAL_BAND)) {
      nband = mask_of(*subs.at(wire::SURFACE_PART_NORMAL_BAND), n);
      nv = reinterpret_cast<const float*>(subs.at(wire::SURFACE_PART_NORMALS)->bulk.data());
    }
    std::size_t c = 0;
    for (int k = b.zlo(); k <= b.zhi(); ++k)
      for (int j = b.ylo(); j <= b.yhi(); ++j)
        for (int i = b.xlo(); i <= b.xhi(); ++i, ++c) {
          const std::size_t g = (std::size_t(k - 1) * NY + (j - 1)) * NX + (i - 1);
          vol[g] = band[c] ? *v++ : liq[c] ? T(1) : T(0);
          if (nv && nband[c])
            for (int a = 0; a < 3; ++a) (*normals)[3 * g + a] = *nv++;
        }
  }
  return vol;
}

template <class T>
void band_is_exact_where_read(int blocks) {
  FakeServer server;
  TempDir dir;
  auto a = open(dir, server.endpoint());
  Fill<T> f;
  ASSERT_TRUE(a->begin_frame(0));
  const int w = NX / blocks;
  for (int b = 0; b < blocks; ++b) a->put_fill_levels(f.block(1 + b * w, (b + 1) * w));
  a->end_frame();
  a->close();
  EXPECT_EQ(a->stats().frames_delivered, 1u);
  const auto parts = surface_parts(server.messages());
  ASSERT_EQ(parts.size(), std::size_t(3 * blocks)) << "LIQUID, BAND and VALUES per block";
  std::size_t travelled = 0;
  for (const Part& p : parts) {
    EXPECT_EQ(p.p.item(), 0u);
    EXPECT_LT(p.p.patch(), std::uint32_t(blocks));
    if (p.p.sub() == wire::SURFACE_PART_VALUES) {
      EXPECT_EQ(p.p.type(), sizeof(T) == 4 ? wire::VALUE_TYPE_FLOAT32 : wire::VALUE_TYPE_FLOAT64);
      EXPECT_EQ(p.p.encoding(), wire::ENCODING_RAW);
      travelled += p.p.records();
    } else {
      EXPECT_EQ(p.p.type(), wire::VALUE_TYPE_UINT8);
      EXPECT_EQ(p.p.digest(),
                wire::cell_mask_digest(p.p.encoding(), reinterpret_cast<const std::uint8_t*>(p.bulk.data()),
                                       p.bulk.size()));
    }
  }
  const auto vol = rebuild<T>(parts);
  std::size_t read = 0;
  for (int k = 1; k <= NZ; ++k)
    for (int j = 1; j <= NY; ++j)
      for (int i = 1; i <= NX; ++i) {
        const T got = vol[(std::size_t(k - 1) * NY + (j - 1)) * NX + (i - 1)], want = f.at(i, j, k);
        // Every cell is on its side; where the mesher reads it (and for NaN), it is the solver's value.
        EXPECT_EQ(got > T(0.5), want > T(0.5)) << i << "," << j << "," << k;
        if (mixed(f, i, j, k, 2) || !std::isfinite(want)) {
          ++read;
          EXPECT_EQ(std::memcmp(&got, &want, sizeof got), 0) << i << "," << j << "," << k << ": " << got;
        }
      }
  EXPECT_GT(read, 100u);
  EXPECT_LT(travelled, std::size_t(NX) * NY * NZ / 3) << "the band is a small part of the field";
}

TEST(AdaptorSurface, OneBlockTravelsAsABandThatIsExactWhereTheMesherReads) {
  band_is_exact_where_read<float>(1);
}
TEST(AdaptorSurface, FourBlocksOfDoublesToo) {
  band_is_exact_where_read<double>(4);
}

TEST(AdaptorSurface, NormalsTravelAtTheCornersOfCrossingCubes) {
  FakeServer server;
  TempDir dir;
  auto a = open(dir, server.endpoint());
  Fill<double> f;
  std::vector<double> n3(f.v.size() * 3);
  for (std::size_t c = 0; c < f.v.size(); ++c)
    for (int k = 0; k < 3; ++k) n3[3 * c + k] = double(c % 97) + 0.25 * k;
  const int lo[3] = {1, 1, 1}, hi[3] = {NX, NY, NZ};
  povstream_patch np;
  povstream_patch_contiguous(&np, lo, hi, 1, n3.data(), POVSTREAM_FLOAT64, 3, 1);
  ASSERT_TRUE(a->begin_frame(0));
  const povstream_patch fp = f.block(1, NX);
  a->put_fill_levels(fp, &np);
  a->end_frame();
  a->close();
  const auto parts = surface_parts(server.messages());
  ASSERT_EQ(parts.size(), 5u) << "LIQUID, BAND, VALUES, NORMAL_BAND, NORMALS";
  EXPECT_EQ(parts[4].p.sub(), unsigned(wire::SURFACE_PART_NORMALS));
  EXPECT_EQ(parts[4].p.components(), 3u);
  EXPECT_EQ(parts[4].p.type(), wire::VALUE_TYPE_FLOAT32);
  std::vector<float> normals;
  rebuild<double>(parts, &normals);
  std::size_t corners = 0;
  for (int k = 1; k <= NZ; ++k)
    for (int j = 1; j <= NY; ++j)
      for (int i = 1; i <= NX; ++i) {
        if (!mixed(f, i, j, k, 1)) continue;
        ++corners;
        const std::size_t g = (std::size_t(k - 1) * NY + (j - 1)) * NX + (i - 1);
        const std::size_t c = (std::size_t(k) * f.ny + j) * f.nx + i;  // in the allocation, with ghosts
        for (int a3 = 0; a3 < 3; ++a3) EXPECT_EQ(normals[3 * g + a3], float(n3[3 * c + a3])) << i << j << k;
      }
  EXPECT_EQ(parts[4].p.records(), corners) << "exactly the corners of crossing cubes (one rank sees all)";
}

TEST(AdaptorSurface, RefusesBadCallsWithClearErrors) {
  FakeServer server;
  TempDir dir;
  auto a = open(dir, server.endpoint());
  Fill<float> f;
  povstream_patch p = f.block(1, NX);
  auto message = [&](const povstream_patch& fill, const povstream_patch* n) -> std::string {
    try {
      a->put_fill_levels(fill, n);
    } catch (const povstream::AdaptorError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message(p, nullptr).find("put_fill_levels outside a frame"), std::string::npos);
  ASSERT_TRUE(a->begin_frame(0));
  povstream_patch three = p;
  three.components = 3;
  EXPECT_NE(message(three, nullptr).find("put_fill_levels('fill'): fill levels have 1 component, got 3"),
            std::string::npos)
      << message(three, nullptr);
  povstream_patch ints = p;
  ints.type = POVSTREAM_UINT8;
  EXPECT_NE(message(ints, nullptr).find("FLOAT32 or FLOAT64"), std::string::npos);
  povstream_patch half = f.block(1, 8, 3);
  EXPECT_NE(message(p, &half).find("the normals' block <1,1,1> to <8,12,10> is not the fill levels' <1,1,1> "
                                   "to <16,12,10>"),
            std::string::npos)
      << message(p, &half);
  povstream_patch outside = p;
  outside.hi[0] = NX + 1;
  EXPECT_NE(message(outside, nullptr).find("is not inside the domain"), std::string::npos);
  a->end_frame();

  TempDir other;
  auto b = open(other, server.endpoint(), "povray { close_timeout 5; }\n");
  ASSERT_TRUE(b->begin_frame(0));
  try {
    b->put_fill_levels(p);
    ADD_FAILURE() << "no freesurface block: an error";
  } catch (const povstream::AdaptorError& e) {
    EXPECT_NE(std::string(e.what()).find("put_fill_levels: the parameter file has no freesurface block"),
              std::string::npos)
        << e.what();
  }
}

// The encoder alone: cells next to another rank's block count as unknown, so their non-default values
// travel; beyond the domain is gas.
TEST(SurfaceBand, CellsNextToOtherRanksTravelUnlessTheyHoldTheirDefault) {
  Fill<float> f;
  for (int k = 1; k <= NZ; ++k)
    for (int j = 1; j <= NY; ++j)
      for (int i = 1; i <= NX; ++i) f.at(i, j, k) = i <= 8 ? 1.f : 0.f;
  f.at(9, 4, 4) = 0.f;       // exactly gas, at the border of block x 9..16: its default, never sent
  f.at(10, 4, 4) = 1e-3f;    // gas, 2 cells from the border: unknown neighbours, sent
  f.at(12, 4, 4) = 1e-3f;    // gas, 4 cells from the border, all gas around it: not sent
  f.at(16, 12, 10) = -0.0f;  // gas, not bitwise 0, at the domain's corner but with gas all around
  povstream::adaptor::SurfaceBand band;
  const povstream_patch p = f.block(9, NX);
  povstream::config::CellBox block;
  block.lo = {9, 1, 1};
  block.hi = {NX, NY, NZ};
  povstream::adaptor::classify_band(p, block, {NX, NY, NZ}, 0.5, true, band);
  auto at = [&](int i, int j, int k) { return std::size_t((k - 1) * NY + (j - 1)) * 8 + (i - 9); };
  EXPECT_EQ(band.band[at(9, 4, 4)], 0);
  EXPECT_EQ(band.band[at(10, 4, 4)], 1);
  EXPECT_EQ(band.band[at(12, 4, 4)], 0);
  EXPECT_EQ(band.band[at(16, 12, 10)], 0);
  EXPECT_EQ(band.band_cells, 1u);
  // Normals: the two layers next to the unknown neighbours are corners of possible crossing cubes.
  EXPECT_EQ(band.normal_band[at(9, 4, 4)], 1);
  EXPECT_EQ(band.normal_band[at(10, 4, 4)], 0);
  EXPECT_EQ(band.normal_cells, std::size_t(NY) * NZ);
  EXPECT_EQ(band.non_finite, 0u);
}

}  // namespace
