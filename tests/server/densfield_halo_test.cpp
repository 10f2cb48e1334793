// The DensField stage's halo, byte for byte: with `interpolation`, each df3 holds its cells and the h
// layers around them, the neighbours' real values inside the domain and the boundary cell repeated
// beyond its walls; a payload beyond the cells the ranks ship is refused with the reason.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "povstream/scene/df3.hpp"
#include "povstream/server/run.hpp"
#include "povstream/server/stages/densfield_stage.hpp"
#include "povstream/test/temp_dir.hpp"

namespace fs = std::filesystem;
using povstream::config::CellBox;
using namespace povstream::server;
using povstream::test::TempDir;

namespace {

constexpr std::array<int, 3> kDomain{4, 3, 2};

// Cell (i, j, k)'s value: a distinct code per cell with precision 1 and range 0..T, T the code of fmax
// (255, or the tricubic headroom's top code for interpolation 2: scene/df3.hpp), so a value is its code.
double code(int i, int j, int k) {
  return 10 * k + 4 * j + i;  // 15..52
}

Payload payload(int rank, int patch, const CellBox& b) {
  Payload p;
  p.rank = rank;
  p.patch = patch;
  p.type = ValueType::Float64;
  p.box = b;
  std::vector<double> v;
  for (int k = b.lo[2]; k <= b.hi[2]; ++k)
    for (int j = b.lo[1]; j <= b.hi[1]; ++j)
      for (int i = b.lo[0]; i <= b.hi[0]; ++i) v.push_back(code(i, j, k));
  p.bulk = std::make_shared<zmq::message_t>(v.data(), v.size() * sizeof(double));
  return p;
}

std::shared_ptr<const RunConfig> run(const std::string& layout, int interpolation) {
  const std::string prm = "povray { layout " + layout + "; DensField { field FIELD_DENS; range 0.." +
                          std::to_string(povstream::scene::df3_top_code(1, interpolation)) +
                          "; precision 1; interpolation " + std::to_string(interpolation) + "; } }\n";
  return make_run_config(1, 1, "halo.prm", prm, kDomain, 1.0, {});
}

int clamp(int v, int lo, int hi) {
  return std::min(std::max(v, lo), hi);
}

// Every voxel of a df3 covering `cells` grown by h: the value of its cell, clamped into the domain.
void expect_halo(const povstream::scene::Df3& d, const CellBox& cells, int h) {
  const CellBox g = cells.grown(h);
  ASSERT_EQ(d.dims, g.size());
  for (int z = 0; z < d.dims[2]; ++z)
    for (int y = 0; y < d.dims[1]; ++y)
      for (int x = 0; x < d.dims[0]; ++x) {
        const int i = clamp(g.lo[0] + x, 1, kDomain[0]), j = clamp(g.lo[1] + y, 1, kDomain[1]),
                  k = clamp(g.lo[2] + z, 1, kDomain[2]);
        EXPECT_EQ(d.at(x, y, z), std::uint32_t(code(i, j, k))) << "voxel " << x << "," << y << "," << z;
      }
}

// Two ranks split in x at 2|3, as the adaptor ships them: each block's part of the grown box.
CompleteFrame two_ranks(const RunConfig& r) {
  CompleteFrame f;
  const CellBox& s = r.povray.densfields[0].shipped;
  f.payloads[PayloadKind::DensField] = {payload(0, 0, s.intersect(CellBox{{1, 1, 1}, {2, 3, 2}})),
                                        payload(1, 0, s.intersect(CellBox{{3, 1, 1}, {4, 3, 2}}))};
  return f;
}

TEST(DensFieldHalo, SeamlessVolumeRepeatsTheBoundaryCellBeyondTheWalls) {
  for (int h : {1, 2}) {
    TempDir out;
    const auto r = run("seamless", h);
    WrittenFrame w;
    stages::DensFieldStage().write(*r, two_ranks(*r), out.path().string(), w);
    EXPECT_TRUE(w.problems.empty()) << w.problems[0];
    const auto d = povstream::scene::read_df3((out.path() / "dat/DensField0_0.df3").string());
    expect_halo(d, CellBox{{1, 1, 1}, kDomain}, h);
  }
}

TEST(DensFieldHalo, EveryPatchGetsItsNeighboursCells) {
  for (int h : {1, 2}) {
    TempDir out;
    const auto r = run("patches", h);
    WrittenFrame w;
    stages::DensFieldStage().write(*r, two_ranks(*r), out.path().string(), w);
    EXPECT_TRUE(w.problems.empty()) << w.problems[0];
    expect_halo(povstream::scene::read_df3((out.path() / "dat/0/DensField0Patch0_0.df3").string()),
                CellBox{{1, 1, 1}, {2, 3, 2}}, h);
    expect_halo(povstream::scene::read_df3((out.path() / "dat/1/DensField0Patch0_0.df3").string()),
                CellBox{{3, 1, 1}, {4, 3, 2}}, h);
  }
}

TEST(DensFieldHalo, PayloadsBeyondTheShippedCellsAreRefused) {
  TempDir out;
  const auto r = run("seamless", 1);
  CompleteFrame f;
  const CellBox inside{{1, 1, 1}, {3, 3, 2}};  // accepted
  f.payloads[PayloadKind::DensField] = {payload(0, 0, inside), payload(1, 0, CellBox{{0, 1, 1}, {1, 1, 1}})};
  WrittenFrame w;
  stages::DensFieldStage().write(*r, f, out.path().string(), w);
  ASSERT_EQ(w.problems.size(), 2u);  // the refused payload, and the cells that did not arrive
  EXPECT_EQ(
      w.problems[0],
      "rank 1 sent DensField 0 patch <0,1,1> to <1,1,1> outside the DensField box <1,1,1> to <4,3,2> and "
      "the 1 layer(s) around it that interpolation 1 reads, <1,1,1> to <4,3,2>");
}

}  // namespace
