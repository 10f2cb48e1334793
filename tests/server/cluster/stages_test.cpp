// The DensField, CellField, Objects and VectorField stages written by K server processes against the same
// frame written by one (SelfComm, the whole frame): a frame of 8 solver ranks (a 2 x 2 x 2 block
// decomposition numbered in space order, one rank with two patches), cut into the processes' shares as
// ingest holds them (share.hpp), gives the same files byte for byte and the same scene files, for every
// mode a user can switch on. The CellField's seamless include may split boxes at the seams between shares:
// there the test asks for the same cells, and prints the box counts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "cluster/payload_exchange.hpp"
#include "cluster/written.hpp"
#include "povstream/scene/cellfield.hpp"
#include "povstream/server/cluster/mpi_comm.hpp"
#include "povstream/server/run.hpp"
#include "povstream/server/stages/cellfield_stage.hpp"
#include "povstream/server/stages/densfield_stage.hpp"
#include "povstream/server/stages/objects_stage.hpp"
#include "povstream/server/stages/vectorfield_stage.hpp"
#include "povstream/wire/cell_mask.hpp"
#include "povstream/wire/object_record.hpp"
#include "share.hpp"

namespace povstream::server::cluster {
namespace {

using config::CellBox;
using test::SharedDir;
using test::share;
namespace rec = wire::object_record;

constexpr std::array<int, 3> kDomain{16, 12, 8};
constexpr int kRanks = 8;

std::unique_ptr<Comm> world() {
  return make_mpi_comm(MPI_COMM_WORLD);
}

std::shared_ptr<const RunConfig> run_of(const std::string& povray) {
  return make_run_config(1, 1, "k.prm", "povray {\n" + povray + "}\n", kDomain, 1.0, {});
}

// Rank r's block: x, y, z halves, x fastest (space order, so that contiguous shares are compact).
CellBox block(int r) {
  const int bx = r % 2, by = (r / 2) % 2, bz = r / 4;
  return CellBox{{1 + 8 * bx, 1 + 6 * by, 1 + 4 * bz}, {8 + 8 * bx, 6 + 6 * by, 4 + 4 * bz}};
}

// Rank r's patches: its block, rank 5's cut in two along y.
std::vector<CellBox> patches(int r) {
  const CellBox b = block(r);
  if (r != 5) return {b};
  CellBox lo = b, hi = b;
  lo.hi[1] = b.lo[1] + 2;
  hi.lo[1] = b.lo[1] + 3;
  return {lo, hi};
}

Payload bulk_payload(int rank, PayloadKind kind, int item, int patch, const CellBox& box, ValueType type,
                     int components, const void* data, std::size_t bytes) {
  Payload p;
  p.rank = rank;
  p.kind = kind;
  p.item = item;
  p.patch = patch;
  p.type = type;
  p.components = components;
  p.box = box;
  p.bulk = std::make_shared<zmq::message_t>(data, bytes);
  return p;
}

// `values` as float64 (even ranks) or float32 (odd ranks), as two solvers' ranks might send them.
Payload values_payload(int rank, PayloadKind kind, int item, int patch, const CellBox& box, int components,
                       const std::vector<double>& values) {
  if (rank % 2 == 0)
    return bulk_payload(rank, kind, item, patch, box, ValueType::Float64, components, values.data(),
                        values.size() * sizeof(double));
  const std::vector<float> f(values.begin(), values.end());
  return bulk_payload(rank, kind, item, patch, box, ValueType::Float32, components, f.data(),
                      f.size() * sizeof(float));
}

CompleteFrame frame_of(std::uint64_t n) {
  CompleteFrame f;
  f.frame = n;
  f.step = 100 * static_cast<std::int64_t>(n);
  f.ranks = kRanks;
  f.ranks_heard = kRanks;
  return f;
}

// --- What K processes wrote, put together on process 0 -------------------------------------------------

// Every process's WrittenFrame on process 0, as the core brings it together (cluster/written.hpp).
WrittenFrame gather_written(Comm& c, WrittenFrame mine) {
  std::vector<std::uint32_t> checksums;
  std::string error;
  cluster::gather_written(c, mine, checksums, error);
  EXPECT_EQ(error, "");
  return mine;
}

// A problem without the "server process N: " the core puts before another process's.
std::vector<std::string> unprefixed(std::vector<std::string> problems) {
  static const std::regex prefix("^server process \\d+: ");
  for (auto& p : problems) p = std::regex_replace(p, prefix, "");
  return problems;
}

template <class T>
std::vector<T> sorted(std::vector<T> v) {
  std::sort(v.begin(), v.end());
  return v;
}

std::map<std::string, std::string> texts(const std::vector<SceneFile>& files) {
  std::map<std::string, std::string> m;
  for (const auto& f : files) EXPECT_TRUE(m.emplace(f.path, f.text).second) << "twice: " << f.path;
  return m;
}

// One frame written both ways: `k` by every process into a shared directory, `one` by process 0 alone.
struct Both {
  std::unique_ptr<SharedDir> k_dir, one_dir;
  WrittenFrame k, one;  // on process 0
};

// Writes `whole` with K processes (each its share) and with one (process 0); a stage's ordered step is
// the caller's.
Both write_both(Comm& c, const Stage& k_stage, const Stage& one_stage, const RunConfig& run,
                const CompleteFrame& whole) {
  Both b;
  b.k_dir = std::make_unique<SharedDir>(c);
  b.one_dir = std::make_unique<SharedDir>(c);
  const CompleteFrame mine = share(whole, c);
  WrittenFrame w;
  w.frame = whole.frame;
  w.step = whole.step;
  k_stage.write(run, mine, b.k_dir->path(), w);
  b.k = gather_written(c, std::move(w));
  if (c.rank() == 0) {
    b.one.frame = whole.frame;
    b.one.step = whole.step;
    one_stage.write(run, whole, b.one_dir->path(), b.one);  // whole.comm is null: the SelfComm
  }
  return b;
}

// Every file under both directories is the same bytes; the lists, byte counts, scene files and problems
// agree. `differ`: files whose contents the caller compares itself.
void expect_same(Comm& c, const Both& b, const std::set<std::string>& differ = {}) {
  if (c.rank() != 0) return;
  const auto k_files = test::files_under(b.k_dir->path()), one_files = test::files_under(b.one_dir->path());
  EXPECT_EQ(k_files, one_files);
  for (const auto& f : one_files) {
    if (differ.count(f)) continue;
    EXPECT_TRUE(test::slurp(*b.k_dir / f) == test::slurp(*b.one_dir / f)) << f << " differs";
  }
  EXPECT_EQ(sorted(b.k.files), sorted(b.one.files));
  EXPECT_EQ(sorted(b.k.files), k_files);  // listed once, by the process that wrote it
  if (differ.empty()) {
    EXPECT_EQ(b.k.bytes, b.one.bytes);
  }
  EXPECT_EQ(texts(b.k.scene_files), texts(b.one.scene_files));
  EXPECT_EQ(sorted(unprefixed(b.k.problems)), sorted(b.one.problems));
}

// --- DensField ----------------------------------------------------------------------------------------------

double density(int df, int i, int j, int k) {
  return 0.5 + 0.45 * std::sin(0.37 * i + 0.11 * df) * std::cos(0.29 * j - 0.23 * k);
}

// Every rank's patches of every DensField as the adaptor ships them (each patch's part of the cells the
// DensField ships: with interpolation its box and the layers around it), a NaN in rank 3's, and an
// invalid payload from rank 6. `sends(rank)`: which ranks' payloads arrived.
CompleteFrame densfield_frame(const RunConfig& run, std::uint64_t n, const std::function<bool(int)>& sends) {
  CompleteFrame f = frame_of(n);
  auto& list = f.payloads[PayloadKind::DensField];
  for (int r = 0; r < kRanks; ++r) {
    if (!sends(r)) continue;
    for (const auto& df : run.povray.densfields) {
      const auto ps = patches(r);
      for (std::size_t patch = 0; patch < ps.size(); ++patch) {
        const CellBox b = ps[patch].intersect(df.shipped);
        if (b.empty()) continue;
        std::vector<double> v;
        for (int k = b.lo[2]; k <= b.hi[2]; ++k)
          for (int j = b.lo[1]; j <= b.hi[1]; ++j)
            for (int i = b.lo[0]; i <= b.hi[0]; ++i) v.push_back(density(df.id, i, j, k) + 0.01 * n);
        if (r == 3) v[v.size() / 2] = std::nan("");
        list.push_back(values_payload(r, PayloadKind::DensField, df.id, static_cast<int>(patch), b, 1, v));
      }
    }
    if (r == 6) {
      const std::vector<double> v(4, 0.5);
      list.push_back(values_payload(r, PayloadKind::DensField, 9, 0, CellBox{{1, 1, 1}, {4, 1, 1}}, 1, v));
    }
  }
  return f;
}

// Three DensFields: the whole domain without interpolation, a box inside the domain whose halo reaches a
// rank that ships halo cells only (x 3..8 with interpolation 1 ships x 2..9), and a box on the walls with
// tricubic interpolation (its halo repeats the boundary layers).
std::string densfields(const std::string& layout) {
  return "layout " + layout +
         ";\n"
         "DensField { field FIELD_DENS; range 0..1; precision 1; }\n"
         "DensField { x L 2..8; y L 2..10; z L 1..7; field FIELD_VELOCITY; range 0..1; precision 2; "
         "interpolation 1; }\n"
         "DensField { x L 0..12; y L 4..12; z L 0..8; field FIELD_DENS; range 0..1; precision 4; "
         "interpolation 2; }\n";
}

void densfield_case(const std::string& layout, const std::function<bool(int)>& sends) {
  auto c = world();
  const auto run = run_of(densfields(layout));
  const stages::DensFieldStage stage;
  for (std::uint64_t n : {0u, 1u}) {
    const Both b = write_both(*c, stage, stage, *run, densfield_frame(*run, n, sends));
    expect_same(*c, b);
    if (c->rank() == 0) {
      EXPECT_FALSE(b.one.files.empty());
      EXPECT_NE(std::find(b.one.problems.begin(), b.one.problems.end(), "3 NaN values written as 0"),
                b.one.problems.end())
          << (b.one.problems.empty() ? "" : b.one.problems[0]);
    }
  }
}

TEST(ClusterStages, DensFieldSeamlessIsOneDf3WrittenTogether) {
  densfield_case("seamless", [](int) { return true; });
}

TEST(ClusterStages, DensFieldPatchesExchangeTheirHalos) {
  densfield_case("patches", [](int) { return true; });
}

// Ranks 4..7 send nothing: with K = 2 process 1 has no DensField payload at all, with K = 3 process 2.
TEST(ClusterStages, DensFieldWithAShareWithoutPayloads) {
  for (const char* layout : {"seamless", "patches"}) densfield_case(layout, [](int r) { return r < 4 && r != 1; });
}

// Interpolation 0 and 1 alone in layout patches (the two ways a patch's df3 is built).
TEST(ClusterStages, DensFieldPatchesWithoutAndWithInterpolation) {
  for (int interpolation : {0, 1}) {
    auto c = world();
    const auto run = run_of("layout patches;\nDensField { field FIELD_DENS; range 0..1; precision 2; interpolation " +
                            std::to_string(interpolation) + "; }\n");
    const stages::DensFieldStage stage;
    const Both b = write_both(*c, stage, stage, *run, densfield_frame(*run, 4, [](int) { return true; }));
    expect_same(*c, b);
  }
}

// --- CellField ----------------------------------------------------------------------------------------------

// Flag 0 (opaque, merged): a porous-looking solid (a block straddling every seam, holes, scattered
// cells); flag 1 (a transparent vis type: one box per cell) and flag 2 (wireframe): walls and a bar.
bool selected(int flag, int i, int j, int k) {
  switch (flag) {
    case 0:
      return (i >= 3 && i <= 13 && j >= 2 && j <= 10 && k >= 2 && k <= 7 && (i * 7 + j * 3 + k) % 11 != 0) ||
             (i * 13 + j * 5 + k * 3) % 17 == 0;
    case 1:
      return j == 12 || (k == 1 && i % 3 == 0);
    default:
      return (i >= 7 && i <= 10 && j >= 5 && j <= 8 && k >= 3 && k <= 6) || i == 16;
  }
}

std::vector<std::uint8_t> mask_of(int flag, const CellBox& b) {
  std::vector<std::uint8_t> m;
  for (int k = b.lo[2]; k <= b.hi[2]; ++k)
    for (int j = b.lo[1]; j <= b.hi[1]; ++j)
      for (int i = b.lo[0]; i <= b.hi[0]; ++i) m.push_back(selected(flag, i, j, k) ? 1 : 0);
  return m;
}

const char* kCellFields =
    "CellField { flag { value 1; } flag { value 2; povvistype 3; } flag { value 4; wireframe; } }\n"
    "CellField { x L 4..16; merge off; flag { value 1; } }\n"
    "PovVisType { id 3; texture pigment{ rgbt <1,1,1,0.5> }; }\n";

CompleteFrame cellfield_frame(const RunConfig& run, std::uint64_t n, const std::function<bool(int)>& sends) {
  CompleteFrame f = frame_of(n);
  auto& list = f.payloads[PayloadKind::CellField];
  for (int r = 0; r < kRanks; ++r) {
    if (!sends(r)) continue;
    for (const auto& cf : run.povray.cellfields)
      for (std::size_t flag = 0; flag < cf.flags.size(); ++flag) {
        const auto ps = patches(r);
        for (std::size_t patch = 0; patch < ps.size(); ++patch) {
          const CellBox b = ps[patch].intersect(cf.box);
          if (b.empty()) continue;
          const auto m = mask_of(static_cast<int>(flag), b);
          std::vector<std::uint8_t> bytes;
          const int encoding = wire::encode_cell_mask(m.data(), m.size(), bytes);
          Payload q = bulk_payload(r, PayloadKind::CellField, cf.id, static_cast<int>(patch), b, ValueType::UInt8,
                                   1, bytes.data(), bytes.size());
          q.encoding = encoding;
          q.sub = static_cast<int>(flag);
          list.push_back(std::move(q));
        }
      }
  }
  return f;
}

// A flag's boxes and edges in an include: by flag, the cells its boxes cover (with how many boxes), and
// its wireframe's cylinders.
struct Drawn {
  std::map<int, std::multiset<std::array<int, 3>>> cells;  // flag -> covered cells (with overlaps)
  std::map<int, int> boxes;
  std::map<int, std::set<std::string>> edges;
  std::map<int, std::size_t> edge_lines;
  std::map<int, long> selected;  // the "N cells as" of the flag's comments, summed
};

Drawn drawn(const std::string& text) {
  Drawn d;
  std::istringstream in(text);
  const std::regex head(R"(^// CellField \d+ flag (\d+) .*: (\d+) cells as)");
  const std::regex box(R"(^box\{<(-?\d+),(-?\d+),(-?\d+)>,<(-?\d+),(-?\d+),(-?\d+)>\})");
  int flag = -1;
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_search(line, m, head)) {
      flag = std::stoi(m[1]);
      d.selected[flag] += std::stol(m[2]);
    } else if (std::regex_search(line, m, box)) {
      // POV-Ray <x,z,y> of the lattice points lo - 1 and hi.
      const int x0 = std::stoi(m[1]) + 1, z0 = std::stoi(m[2]) + 1, y0 = std::stoi(m[3]) + 1;
      const int x1 = std::stoi(m[4]), z1 = std::stoi(m[5]), y1 = std::stoi(m[6]);
      ++d.boxes[flag];
      for (int k = z0; k <= z1; ++k)
        for (int j = y0; j <= y1; ++j)
          for (int i = x0; i <= x1; ++i) d.cells[flag].insert({i, j, k});
    } else if (line.rfind("cylinder{", 0) == 0) {
      d.edges[flag].insert(line);
      ++d.edge_lines[flag];
    }
  }
  return d;
}

// The cells of `box` that no ray can reach in one process's build: enclosed on all six sides by
// selected cells inside the box.
std::set<std::array<int, 3>> enclosed(int flag, const CellBox& box) {
  std::set<std::array<int, 3>> out;
  for (int k = box.lo[2] + 1; k < box.hi[2]; ++k)
    for (int j = box.lo[1] + 1; j < box.hi[1]; ++j)
      for (int i = box.lo[0] + 1; i < box.hi[0]; ++i)
        if (selected(flag, i, j, k) && selected(flag, i - 1, j, k) && selected(flag, i + 1, j, k) &&
            selected(flag, i, j - 1, k) && selected(flag, i, j + 1, k) && selected(flag, i, j, k - 1) &&
            selected(flag, i, j, k + 1))
          out.insert({i, j, k});
  return out;
}

void expect_same_cells(const RunConfig& run, int cf_id, const std::string& k_text, const std::string& one_text,
                       int processes, const std::function<bool(int)>& sends) {
  const auto& cf = run.povray.cellfields[static_cast<std::size_t>(cf_id)];
  Drawn k = drawn(k_text), one = drawn(one_text);
  for (std::size_t flag = 0; flag < cf.flags.size(); ++flag) {
    const int f = static_cast<int>(flag);
    std::set<std::array<int, 3>> sel;  // the cells that arrived selected
    for (int r = 0; r < kRanks; ++r)
      if (sends(r))
        for (const CellBox& p : patches(r)) {
          const CellBox b = p.intersect(cf.box);
          for (int z = b.lo[2]; z <= b.hi[2]; ++z)
            for (int y = b.lo[1]; y <= b.hi[1]; ++y)
              for (int x = b.lo[0]; x <= b.hi[0]; ++x)
                if (selected(f, x, y, z)) sel.insert({x, y, z});
        }
    const std::set<std::array<int, 3>> k_cells(k.cells[f].begin(), k.cells[f].end()),
        one_cells(one.cells[f].begin(), one.cells[f].end());
    EXPECT_EQ(k.selected[f], static_cast<long>(sel.size())) << "flag " << f;
    EXPECT_EQ(one.selected[f], static_cast<long>(sel.size())) << "flag " << f;
    const bool merged = scene::cell_build_options(run.povray, cf, flag).merge;
    if (!merged) {
      // One box per cell: exactly the selected cells, each once, in both.
      EXPECT_TRUE(k_cells == sel) << "CellField " << cf_id << " flag " << f;
      EXPECT_TRUE(one_cells == sel) << "CellField " << cf_id << " flag " << f;
      EXPECT_EQ(k.cells[f].size(), sel.size());
      EXPECT_EQ(k.boxes[f], one.boxes[f]);
    } else {
      // An opaque union: its boxes cover every selected cell a ray can reach (which one process leaves
      // out, it may cover or not: never seen) and nothing else. So the same cells outside those
      // enclosed for one process, the same surface, the same picture.
      const auto hidden = enclosed(f, cf.box);
      for (const auto& cell : sel)
        if (!hidden.count(cell)) {
          EXPECT_TRUE(k_cells.count(cell)) << "flag " << f << " cell not drawn by K";
          EXPECT_TRUE(one_cells.count(cell)) << "flag " << f << " cell not drawn by one";
        }
      for (const auto& cell : k_cells) EXPECT_TRUE(sel.count(cell)) << "flag " << f << ": a cell not selected";
      for (const auto& cell : one_cells) EXPECT_TRUE(sel.count(cell)) << "flag " << f << ": a cell not selected";
    }
    // The wireframe: the same edges (an edge on a seam between shares is drawn by both sides).
    EXPECT_EQ(k.edges[f], one.edges[f]) << "flag " << f;
    std::cout << "CellField " << cf_id << " flag " << f << (merged ? " (merged)" : " (a box per cell)") << ": "
              << one.boxes[f] << " boxes with K = 1, " << k.boxes[f] << " with K = " << processes;
    if (one.edge_lines[f]) std::cout << "; edges " << one.edge_lines[f] << " and " << k.edge_lines[f];
    std::cout << "\n";
  }
}

void cellfield_case(const std::string& layout, const std::function<bool(int)>& sends) {
  auto c = world();
  const auto run = run_of("layout " + layout + ";\n" + kCellFields);
  const stages::CellFieldStage stage;
  const Both b = write_both(*c, stage, stage, *run, cellfield_frame(*run, 3, sends));
  if (layout == "patches") return expect_same(*c, b);
  // Seamless: the same files, the includes with the same cells.
  std::set<std::string> includes;
  for (const auto& cf : run->povray.cellfields) includes.insert(scene::cellfield_frame_inc_path(cf.id, 3));
  expect_same(*c, b, includes);
  if (c->rank() != 0) return;
  for (const auto& cf : run->povray.cellfields) {
    const std::string rel = scene::cellfield_frame_inc_path(cf.id, 3);
    const std::string k = test::slurp(*b.k_dir / rel), one = test::slurp(*b.one_dir / rel);
    EXPECT_EQ(k.rfind("// CellField " + std::to_string(cf.id) + ", frame 3 (step 300)\n", 0), 0u) << k;
    expect_same_cells(*run, cf.id, k, one, c->size(), sends);
  }
  std::uint64_t k_bytes = 0;
  for (const auto& f : test::files_under(b.k_dir->path())) k_bytes += test::slurp(*b.k_dir / f).size();
  EXPECT_EQ(b.k.bytes, k_bytes);
}

TEST(ClusterStages, CellFieldSeamlessSelectsTheSameCells) {
  cellfield_case("seamless", [](int) { return true; });
}

TEST(ClusterStages, CellFieldPatchesIsTheSameBytes) {
  cellfield_case("patches", [](int) { return true; });
}

TEST(ClusterStages, CellFieldWithAShareWithoutPayloads) {
  for (const char* layout : {"seamless", "patches"}) cellfield_case(layout, [](int r) { return r < 4 && r != 2; });
}

// A rank's include that cannot be written (its directory is a file) fails the frame on every process,
// and no process is left waiting in the stage's collectives.
TEST(ClusterStages, AProcesssFailedWriteFailsTheFrameOnEveryProcess) {
  auto c = world();
  const auto run = run_of(std::string("layout patches;\n") + kCellFields);
  SharedDir dir(*c);
  if (c->rank() == 0) {
    std::filesystem::create_directories(dir / "dat");
    std::ofstream(dir / "dat/7") << "not a directory";
  }
  c->all(true);  // the file is there before any process writes
  const CompleteFrame mine = share(cellfield_frame(*run, 3, [](int) { return true; }), *c);
  WrittenFrame w;
  EXPECT_THROW(stages::CellFieldStage().write(*run, mine, dir.path(), w), std::runtime_error);
  // Again, a later collective meets.
  EXPECT_EQ(c->sum(1), c->size());
}

// --- Objects -------------------------------------------------------------------------------------------------

std::array<double, rec::kDoubles> object(std::uint64_t id, int vis, double x, double y, double z, double fz) {
  std::array<double, rec::kDoubles> r{};
  rec::put_id(r.data(), id);
  r[rec::kShape] = rec::kShapeSphere;
  r[rec::kVisType] = vis;
  r[rec::kSize] = 1.25;
  r[rec::kPosition] = x, r[rec::kPosition + 1] = y, r[rec::kPosition + 2] = z;
  r[rec::kRotation] = 1;
  r[rec::kVelocity] = 0.01 * static_cast<double>(id % 5);
  r[rec::kForce + 2] = fz;
  return r;
}

// The rank whose block holds point (x, y, z) (cell i covers [i-1, i]).
int owner(double x, double y, double z) {
  for (int r = 0; r < kRanks; ++r) {
    const CellBox b = block(r);
    if (x >= b.lo[0] - 1 && x < b.hi[0] && y >= b.lo[1] - 1 && y < b.hi[1] && z >= b.lo[2] - 1 && z < b.hi[2])
      return r;
  }
  return 0;
}

// Frame n: 12 spheres drifting along +x (crossing the ranks' borders, so their owners change), each
// reported by the rank that holds it, sphere 7 also by the next rank (a shadow copy: the lower rank's
// kept); one bad record from rank 6; rank 2 sends two payloads. `sends(rank, n)`: who sent.
CompleteFrame objects_frame(std::uint64_t n, const std::function<bool(int, std::uint64_t)>& sends) {
  CompleteFrame f = frame_of(n);
  std::map<std::pair<int, int>, std::vector<std::array<double, rec::kDoubles>>> by;  // (rank, patch)
  for (std::uint64_t id = 0; id < 12; ++id) {
    const double x = 1.5 + 1.3 * static_cast<double>(id) + 2.5 * static_cast<double>(n), y = 1 + (id * 7) % 11,
                 z = 0.5 + (id * 3) % 8;
    const auto r = object(0x9000000000000000ull + id * 977, id % 3 == 0 ? 0 : 1, std::fmod(x, 16.0), y, z,
                          0.1 * static_cast<double>(id) - 0.3 * static_cast<double>(n));
    const int o = owner(r[rec::kPosition], y, z);
    by[{o, o == 2 ? static_cast<int>(id % 2) : 0}].push_back(r);
    if (id == 7) by[{(o + 1) % kRanks, 0}].push_back(object(0x9000000000000000ull + id * 977, 1, 3, 3, 3, 9));
  }
  auto bad = object(1, 1, 2, 2, 2, 0);
  bad[rec::kPosition] = std::nan("");
  by[{6, 0}].push_back(bad);
  auto& list = f.payloads[PayloadKind::Objects];
  for (const auto& [where, records] : by) {
    if (!sends(where.first, n)) continue;
    Payload p = bulk_payload(where.first, PayloadKind::Objects, 0, where.second, CellBox{}, ValueType::Float64,
                             static_cast<int>(rec::kDoubles), records.data(),
                             records.size() * sizeof(records[0]));
    p.gridded = false;
    p.records = records.size();
    list.push_back(std::move(p));
  }
  return f;
}

void objects_case(const std::function<bool(int, std::uint64_t)>& sends) {
  auto c = world();
  const auto run = run_of("PovVisType { id 1; texture pigment{ rgb <1,0,0> }; track; force; }\n");
  stages::ObjectsStage k_stage, one_stage;  // each keeps its own history
  for (std::uint64_t n = 0; n < 5; ++n) {
    Both b = write_both(*c, k_stage, one_stage, *run, objects_frame(n, sends));
    if (c->rank() == 0) {
      k_stage.commit(*run, b.k);
      one_stage.commit(*run, b.one);
      EXPECT_EQ(b.one.scene_files.size(), 1u);
    }
    expect_same(*c, b);
  }
  if (c->rank() == 0) {
    EXPECT_EQ(k_stage.duplicates(), one_stage.duplicates());
    EXPECT_EQ(k_stage.rejected(), one_stage.rejected());
    EXPECT_GT(one_stage.duplicates(), 0u);
  }
}

TEST(ClusterStages, ObjectsAreGatheredWithTracksAndForcesInFrameOrder) {
  objects_case([](int, std::uint64_t) { return true; });
}

// In frames 1 and 3 the ranks from 4 on send no objects: with K = 2 process 1 has none, with K = 3
// process 2; objects not in a frame keep their last state.
TEST(ClusterStages, ObjectsWithAShareWithoutPayloads) {
  objects_case([](int r, std::uint64_t n) { return r < 4 || n % 2 == 0; });
}

// --- VectorField ----------------------------------------------------------------------------------------------

std::array<double, 3> velocity(double x, double y, double z) {
  return {-0.004 * (y - 6), 0.004 * (x - 8), 0.0005 * std::sin(z)};
}

// Each rank's samples of each VectorField (the samples whose cells lie in its patches).
CompleteFrame vectorfield_frame(const RunConfig& run, std::uint64_t n, const std::function<bool(int)>& sends) {
  CompleteFrame f = frame_of(n);
  auto& list = f.payloads[PayloadKind::VectorField];
  for (int r = 0; r < kRanks; ++r) {
    if (!sends(r)) continue;
    for (const auto& vf : run.povray.vectorfields) {
      const auto ps = patches(r);
      for (std::size_t patch = 0; patch < ps.size(); ++patch) {
        const CellBox s = vf.samples_in(ps[patch]);
        if (s.empty()) continue;
        std::vector<double> v;
        for (int k = s.lo[2]; k <= s.hi[2]; ++k)
          for (int j = s.lo[1]; j <= s.hi[1]; ++j)
            for (int i = s.lo[0]; i <= s.hi[0]; ++i)
              for (double c3 : velocity(vf.cell_of_sample(0, i) - 0.5, vf.cell_of_sample(1, j) - 0.5,
                                        vf.cell_of_sample(2, k) - 0.5))
                v.push_back(c3 * (1 + 0.1 * static_cast<double>(n)));
        list.push_back(values_payload(r, PayloadKind::VectorField, vf.id, static_cast<int>(patch), s, 3, v));
      }
    }
  }
  return f;
}

void vectorfield_case(const std::function<bool(int)>& sends) {
  auto c = world();
  const auto run = run_of(
      "VectorField { field FIELD_VELOCITY; stride 2; range 0..0.04; glyphs { scale 40; } streamlines { "
      "line { from L <2.5,6,4.5>; to L <13.5,6,4.5>; count 5; } point { at L <8,9.5,2.5>; } step 0.5; radius "
      "0.2; } }\n"
      "VectorField { field FIELD_VELOCITY; z L 4..4; stride 3; range 0..0.04; glyphs { scale 30; radius 0.3; } "
      "}\n");
  const stages::VectorFieldStage stage;
  for (std::uint64_t n : {0u, 1u}) {
    const Both b = write_both(*c, stage, stage, *run, vectorfield_frame(*run, n, sends));
    expect_same(*c, b);
    if (c->rank() == 0) {
      EXPECT_EQ(b.one.scene_files.size(), 2u);
      if (b.one.scene_files.size() == 2) {
        EXPECT_NE(b.one.scene_files[0].text.find("sphere_sweep"), std::string::npos);
        EXPECT_NE(b.one.scene_files[1].text.find("cone"), std::string::npos);
      }
    }
  }
}

TEST(ClusterStages, VectorFieldIsGatheredIntoOneLattice) {
  vectorfield_case([](int) { return true; });
}

TEST(ClusterStages, VectorFieldWithAShareWithoutPayloads) {
  vectorfield_case([](int r) { return r < 4; });
}

// --- The common machinery -------------------------------------------------------------------------------------

TEST(ClusterStages, PayloadsTravelWithEveryFieldAndTheirValues) {
  auto c = world();
  std::vector<double> v{1.5, -2, 3};
  Payload p = values_payload(c->rank() * 2, PayloadKind::VectorField, 3, 2, CellBox{{1, 2, 3}, {1, 2, 3}}, 3, v);
  p.sub = 4;
  p.encoding = 1;
  const std::vector<Payload> all = gather_payloads(*c, {&p}, 0);
  const auto fields = allgather_payload_fields(*c, {&p, &p});
  ASSERT_EQ(fields.size(), static_cast<std::size_t>(c->size()));
  for (int q = 0; q < c->size(); ++q) {
    ASSERT_EQ(fields[q].size(), 2u);
    EXPECT_EQ(fields[q][1].rank, 2 * q);
    EXPECT_EQ(fields[q][1].bulk, nullptr);
    EXPECT_EQ(fields[q][1].box, p.box);
  }
  if (c->rank() != 0) {
    EXPECT_TRUE(all.empty());
    return;
  }
  ASSERT_EQ(all.size(), static_cast<std::size_t>(c->size()));
  for (int q = 0; q < c->size(); ++q) {
    const Payload& g = all[static_cast<std::size_t>(q)];
    EXPECT_EQ(g.rank, 2 * q);
    EXPECT_EQ(g.kind, PayloadKind::VectorField);
    EXPECT_EQ(g.item, 3);
    EXPECT_EQ(g.sub, 4);
    EXPECT_EQ(g.patch, 2);
    EXPECT_EQ(g.type, ValueType::Float64);
    EXPECT_EQ(g.components, 3);
    EXPECT_TRUE(g.gridded);
    EXPECT_EQ(g.box, p.box);
    ASSERT_EQ(g.bytes(), 3 * sizeof(double));
    EXPECT_EQ(std::memcmp(g.data(), v.data(), g.bytes()), 0);
  }
}

}  // namespace
}  // namespace povstream::server::cluster
