// adaptor/src/extract.cpp against a plain per-cell reference, for every layout the adaptor accepts, both
// value types, boxes whose rows start and end off the streaming stores' 16/32/64-byte boundaries, rows
// longer than one staged piece, and output buffers at every offset the allocator can hand out.
#include "extract.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <vector>

namespace {

using povstream::config::CellBox;

enum class Layout { Soa, Aos, Strided };

struct Block {
  int lo[3], hi[3], ghost;
  int components;
  Layout layout;
  int nx() const { return hi[0] - lo[0] + 1 + 2 * ghost; }
  int ny() const { return hi[1] - lo[1] + 1 + 2 * ghost; }
  int nz() const { return hi[2] - lo[2] + 1 + 2 * ghost; }
  std::size_t cells() const { return static_cast<std::size_t>(nx()) * ny() * nz(); }
};

// A solver-like allocation with distinct values everywhere, and its patch descriptor.
template <class T>
struct Field {
  Block b;
  std::vector<T> data;
  povstream_patch patch{};

  explicit Field(const Block& blk) : b(blk) {
    // Strided: x stride 2 (every other value unused), components 1 apart, as in a padded AoS record.
    const std::size_t per_cell = b.layout == Layout::Strided ? (b.components == 1 ? 2 : 4) : b.components;
    data.resize(b.cells() * per_cell);
    for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<T>(0.001 * (i % 9973) - 3.1);
    for (int a = 0; a < 3; ++a) patch.lo[a] = b.lo[a], patch.hi[a] = b.hi[a];
    patch.ghost = b.ghost;
    patch.data = data.data();
    patch.type = sizeof(T) == 8 ? POVSTREAM_FLOAT64 : POVSTREAM_FLOAT32;
    patch.components = b.components;
    const std::int64_t nx = b.nx(), ny = b.ny();
    if (b.layout == Layout::Strided) {
      patch.stride_x = static_cast<std::int64_t>(per_cell);
      patch.stride_c = 1;
    } else if (b.layout == Layout::Aos && b.components == 3) {
      patch.stride_x = 3;
      patch.stride_c = 1;
    } else {
      patch.stride_x = 1;
      patch.stride_c = static_cast<std::int64_t>(b.cells());
    }
    patch.stride_y = nx * patch.stride_x;
    patch.stride_z = ny * patch.stride_y;
  }

  const T* at(int i, int j, int k) const {
    return data.data() + (i - b.lo[0] + b.ghost) * patch.stride_x + (j - b.lo[1] + b.ghost) * patch.stride_y +
           (k - b.lo[2] + b.ghost) * patch.stride_z;
  }
  T expected(int i, int j, int k) const {
    const T* v = at(i, j, k);
    if (b.components == 1) return *v;
    const double x = v[0], y = v[patch.stride_c], z = v[2 * patch.stride_c];
    return static_cast<T>(std::sqrt(x * x + y * y + z * z));
  }
};

// The output starts `out_offset` bytes past a 64-byte boundary (the widest streaming store), exactly:
// the buffer is aligned here rather than trusting the allocator's alignment.
template <class T>
void check(const Block& blk, const CellBox& box, std::size_t out_offset) {
  const Field<T> f(blk);
  const std::size_t n = static_cast<std::size_t>(box.cells());
  // Guard bytes on both sides catch any store outside the output.
  std::vector<std::uint8_t> raw(n * sizeof(T) + out_offset + 128 + 64, 0xAB);
  const std::size_t base = (64 - reinterpret_cast<std::uintptr_t>(raw.data()) % 64) % 64;
  std::uint8_t* out = raw.data() + base + out_offset;
  ASSERT_EQ(reinterpret_cast<std::uintptr_t>(out) % 64, out_offset % 64);
  povstream::adaptor::extract(f.patch, box, out);
  const std::size_t begin = base + out_offset, end = begin + n * sizeof(T);
  for (std::size_t i = 0; i < begin; ++i) ASSERT_EQ(raw[i], 0xAB) << "store before the output";
  for (std::size_t i = end; i < raw.size(); ++i) ASSERT_EQ(raw[i], 0xAB) << "store after the output";
  std::size_t idx = 0;
  for (int k = box.lo[2]; k <= box.hi[2]; ++k)
    for (int j = box.lo[1]; j <= box.hi[1]; ++j)
      for (int i = box.lo[0]; i <= box.hi[0]; ++i, ++idx) {
        T got;
        std::memcpy(&got, out + idx * sizeof(T), sizeof(T));
        ASSERT_EQ(got, f.expected(i, j, k)) << "cell <" << i << "," << j << "," << k << ">";
      }
}

CellBox make_box(int x0, int x1, int y0, int y1, int z0, int z1) {
  CellBox b;
  b.lo[0] = x0, b.hi[0] = x1, b.lo[1] = y0, b.hi[1] = y1, b.lo[2] = z0, b.hi[2] = z1;
  return b;
}

template <class T>
void every_case(int components, Layout layout) {
  // A block at an offset in the domain, with one ghost layer.
  const Block blk{{11, 21, 31}, {47, 40, 39}, 1, components, layout};
  // Whole block; odd widths (rows end off every vector boundary); one cell; one plane (Listing 4).
  const CellBox boxes[] = {make_box(11, 47, 21, 40, 31, 39), make_box(12, 44, 22, 38, 32, 36),
                           make_box(13, 13, 25, 25, 33, 33), make_box(11, 47, 21, 40, 35, 35)};
  for (const CellBox& box : boxes)
    for (std::size_t offset : {0, 4, 8, 16, 24, 40}) {  // malloc alignment is 16; pool payloads 64
      if (offset % sizeof(T) != 0) continue;
      SCOPED_TRACE("box " + box.str() + ", output offset " + std::to_string(offset));
      check<T>(blk, box, offset);
    }
}

TEST(Extract, ScalarContiguousRows) {
  every_case<double>(1, Layout::Soa);
  every_case<float>(1, Layout::Soa);
}
TEST(Extract, ScalarStridedRows) {
  every_case<double>(1, Layout::Strided);
  every_case<float>(1, Layout::Strided);
}
TEST(Extract, VectorNormOneComponentPlaneAfterTheOther) {
  every_case<double>(3, Layout::Soa);
  every_case<float>(3, Layout::Soa);
}
TEST(Extract, VectorNormInterleaved) {
  every_case<double>(3, Layout::Aos);
  every_case<float>(3, Layout::Aos);
}
TEST(Extract, VectorNormStrided) {
  every_case<double>(3, Layout::Strided);
  every_case<float>(3, Layout::Strided);
}

// Rows longer than the 4 KiB piece a computed row is produced in (1500 doubles = 12000 bytes).
TEST(Extract, RowsLongerThanOnePiece) {
  for (Layout layout : {Layout::Soa, Layout::Aos, Layout::Strided}) {
    const Block blk{{1, 1, 1}, {1500, 3, 2}, 1, 3, layout};
    check<double>(blk, make_box(1, 1500, 1, 3, 1, 2), 8);
    check<float>(blk, make_box(2, 1499, 1, 3, 2, 2), 4);
    const Block scalar{{1, 1, 1}, {1500, 3, 2}, 1, 1, layout};
    check<double>(scalar, make_box(1, 1500, 1, 3, 1, 2), 0);
  }
}

// Boxes of hundreds of KiB, as whole solver blocks are: rows of odd lengths (ending off every vector
// boundary), outputs off every 16/32/64-byte boundary (floats also off every 8-byte one), and a box of
// one-cell rows.
TEST(Extract, LargeBoxesWithOddRows) {
  const Block blk{{1, 1, 1}, {101, 37, 23}, 1, 1, Layout::Soa};  // 101 x 37 x 23 cells: 688 KiB of doubles
  for (std::size_t offset : {0, 8, 24, 40}) {
    SCOPED_TRACE("double output offset " + std::to_string(offset));
    check<double>(blk, make_box(1, 101, 1, 37, 1, 23), offset);
    check<double>(blk, make_box(2, 100, 3, 37, 1, 22), offset);  // 99-cell rows, 35 x 22 of them
  }
  check<float>(blk, make_box(1, 101, 1, 37, 1, 23), 0);
  for (std::size_t offset : {4, 12, 20, 36, 60}) {
    SCOPED_TRACE("float output offset " + std::to_string(offset));
    ASSERT_NE(offset % 8, 0u) << "the unaligned cases must be off the 8-byte boundary";
    check<float>(blk, make_box(1, 101, 1, 37, 1, 23), offset);
    check<float>(blk, make_box(5, 93, 1, 36, 2, 23), offset);  // 89 floats = 356 bytes a row
  }
  const Block rows_of_one{{1, 1, 1}, {1, 300, 80}, 0, 1, Layout::Soa};  // 24000 one-cell rows
  check<double>(rows_of_one, make_box(1, 1, 1, 300, 1, 80), 8);
}

TEST(Extract, NormKeepsDoublePrecisionForFloatInput) {
  // 3-4-12 triangle scaled to the edge of float: squaring in float would overflow to +Inf.
  const Block blk{{1, 1, 1}, {1, 1, 1}, 0, 3, Layout::Soa};
  Field<float> f(blk);
  f.data = {3e37f, 4e37f, 12e37f};
  f.patch.data = f.data.data();
  float out = 0;
  povstream::adaptor::extract(f.patch, make_box(1, 1, 1, 1, 1, 1), &out);
  EXPECT_FLOAT_EQ(out, 13e37f);
}

// Double components whose squares overflow (|v| ~ 1e200) or are subnormal (|v| ~ 1e-160): the plain
// formula gives +Inf or a few correct digits; the adaptor recomputes those cells scaled. In every
// layout, among ordinary cells, zero vectors, NaN and infinite components.
TEST(Extract, NormOfDoubleAtExtremeMagnitudes) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
  struct Cell {
    double x, y, z, norm;
  };
  const Cell cells[] = {
      {3e200, 4e200, 12e200, 13e200},        // squares overflow
      {-3e-160, 4e-160, -12e-160, 13e-160},  // squares subnormal
      {1e300, 0, 0, 1e300},                  // one huge component
      {3e-158, 0, 4e-158, 5e-158},           // squares partly below the smallest subnormal
      {3, 4, 12, 13},                        // ordinary
      {0, 0, 0, 0},                          // zero vector (obstacle cells)
      {inf, 1, 1, inf},
      {nan, 1, 1, nan},
      {1e-170, 1e-170, 1e-170, 0},  // documented limit: every square flushes to 0
  };
  const int n = static_cast<int>(std::size(cells));
  for (Layout layout : {Layout::Soa, Layout::Aos, Layout::Strided}) {
    SCOPED_TRACE(static_cast<int>(layout));
    const Block blk{{1, 1, 1}, {n, 1, 1}, 0, 3, layout};
    Field<double> f(blk);
    for (int i = 0; i < n; ++i) {
      double* v = f.data.data() + i * f.patch.stride_x;
      v[0] = cells[i].x, v[f.patch.stride_c] = cells[i].y, v[2 * f.patch.stride_c] = cells[i].z;
    }
    std::vector<double> out(n);
    povstream::adaptor::extract(f.patch, make_box(1, n, 1, 1, 1, 1), out.data());
    for (int i = 0; i < n; ++i) {
      const double want = cells[i].norm;
      if (std::isnan(want))
        EXPECT_TRUE(std::isnan(out[i])) << "cell " << i;
      else if (std::isinf(want) || want == 0)
        EXPECT_EQ(out[i], want) << "cell " << i;
      else
        EXPECT_NEAR(out[i] / want, 1.0, 4 * std::numeric_limits<double>::epsilon()) << "cell " << i;
    }
  }
}

}  // namespace
