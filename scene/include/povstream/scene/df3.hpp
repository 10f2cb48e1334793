#pragma once
// POV-Ray density files (df3): a 6-byte header of three big-endian uint16 dimensions (x, y, z), then
// dims[0]*dims[1]*dims[2] big-endian unsigned voxels of 1, 2 or 4 bytes, x fastest, then y, then z.
// POV-Ray reads a voxel v as v / (2^(8p) - 1).
//
// Quantization (the report's Eq. 1, done right):
//   q = round_half_up( (clamp(f, fmin, fmax) - fmin) / (fmax - fmin) * (2^(8p) - 1) ),  in double
// so fmin -> 0 and fmax -> 2^(8p)-1 exactly (the report's 2^(8p) overflows p bytes at fmax), and
// POV-Ray's v/(2^(8p)-1) inverts it with error at most (fmax-fmin)/(2(2^(8p)-1)).
// NaN -> 0 (counted); +Inf -> 2^(8p)-1 and -Inf -> 0 (counted with the clamped values).
//
// Tricubic headroom (interpolation 2 only): fmax maps to the top code T = df3_top_code(p, 2) below
// 2^(8p)-1, i.e. q = round_half_up((clamp(f) - fmin)/(fmax - fmin) * T). POV-Ray's tricubic density_file
// lookup (intp3() in source/core/material/pattern.cpp: Catmull-Rom in each axis, the tensor product of
// three) overshoots: its weights at fraction t in one axis have negative parts summing to t(1-t)/2, at
// most 1/8 at t = 1/2, and the positive weights of the 3-D product then sum to at most
// ((1 + 2/8)^3 + 1)/2 = 189/128. POV-Ray returns a pattern value v >= 1.00001 as fmod(v, 1.00001) (the
// wave's ramp), i.e. an overshoot past the top code wraps to near 0; with codes in 0..T, T*189/128 <=
// 2^(8p)-1, the interpolant stays <= 1 and never wraps. (Below 0 POV-Ray clamps to 0, which only moves
// an undershoot toward the data: no headroom there.) The access function decodes with the same T:
// value = fmin + v * (2^(8p)-1)/T * (fmax - fmin), so the cell centres return the solver's values with
// error at most (fmax-fmin)/(2T), the plain bound times (2^(8p)-1)/T, about 189/128. Interpolation 0
// and 1 (trilinear never leaves the data's hull) keep T = 2^(8p)-1: the same bytes as without headroom.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace povstream::scene {

enum class ValueType { Float32, Float64 };
std::size_t value_size(ValueType t);

struct QuantizeStats {
  std::uint64_t values = 0;
  std::uint64_t nan = 0;    // became 0
  std::uint64_t below = 0;  // < fmin (including -Inf): became 0
  std::uint64_t above = 0;  // > fmax (including +Inf): became 2^(8p)-1
  QuantizeStats& operator+=(const QuantizeStats& o);
};

// The largest code of a p-byte voxel, 2^(8p)-1 (POV-Ray reads a voxel v as v / max code).
std::uint32_t df3_max_code(int precision);
// The code that fmax maps to for a DensField read with `interpolation` (0 none, 1 trilinear, 2
// tricubic): df3_max_code(p) for 0 and 1, floor(df3_max_code(p) * 128/189) for 2 (the tricubic headroom
// above). The one place of that mapping: the Quantizer's codes and the access function's decode factor
// (densfield_decode_factor) both come from it. Throws std::invalid_argument for a bad precision.
std::uint32_t df3_top_code(int precision, int interpolation);
// What the access function multiplies POV-Ray's pattern value v/(2^(8p)-1) by to get (f-fmin)/(fmax-fmin):
// {max code, top code}, the factor max/top written as that ratio of integers (exact in POV-Ray's double).
struct DecodeFactor {
  std::uint32_t max_code, top_code;
  bool identity() const { return max_code == top_code; }
};
DecodeFactor densfield_decode_factor(int precision, int interpolation);

class Quantizer {
 public:
  // Throws std::invalid_argument unless precision is 1, 2 or 4 and lo < hi (both finite). `interpolation`
  // is the DensField's (0, 1, 2): 2 quantizes fmax to df3_top_code(p, 2), leaving the tricubic headroom.
  Quantizer(double lo, double hi, int precision, int interpolation = 0);
  int precision() const { return precision_; }
  double lo() const { return lo_; }
  double hi() const { return hi_; }
  std::uint32_t max_code() const { return max_code_; }  // the df3's largest code, 2^(8p)-1
  std::uint32_t top_code() const { return top_code_; }  // the code of hi: max_code() unless headroom
  // The quantization bound of values within [lo, hi]: (hi - lo) / (2 top_code()).
  double error_bound() const { return (hi_ - lo_) / (2.0 * static_cast<double>(top_code_)); }

  // Quantizes n contiguous values into n*precision big-endian bytes at dst. Any alignment; vectorized
  // (AVX-512/AVX2/SSE2 picked at run time). Rounding is exactly half up of t = (v - lo) * scale with
  // scale = top_code()/(hi-lo); codes are clamped to 0..top_code().
  QuantizeStats run(const void* src, ValueType type, std::size_t n, std::uint8_t* dst) const;
  // Quantizes a block of size[0]*size[1]*size[2] values, contiguous in src (x fastest, then y, then z),
  // into dst where consecutive x-rows start row_stride bytes apart and consecutive z-slices slice_stride
  // bytes apart: e.g. a patch into its place inside a stitched volume. Same bytes and counts as run() row
  // by row, but short rows are quantized together through a staging buffer (docs/BENCHMARKS.md §3).
  QuantizeStats run_box(const void* src, ValueType type, const std::array<int, 3>& size, std::uint8_t* dst,
                        std::size_t row_stride, std::size_t slice_stride) const;
  // The value the scene's access function returns for a code: lo + code/top_code() * (hi - lo) (POV-Ray's
  // code/(2^(8p)-1) times the decode factor (2^(8p)-1)/top_code()). Inline: error reports decode every
  // value.
  double decode(std::uint32_t code) const {
    return lo_ + static_cast<double>(code) / static_cast<double>(top_code_) * (hi_ - lo_);
  }

 private:
  double lo_, hi_;
  int precision_;
  std::uint32_t max_code_, top_code_;
  double scale_;       // top_code / (hi - lo)
  float lo_f_, hi_f_;  // float32 input: (double)v < lo  <=>  v < lo_f_,  (double)v > hi  <=>  v > hi_f_
};

// The instruction set of the quantization kernels in use: "avx512", "avx2" or "baseline" (the best the
// CPU supports; the environment variable POVSTREAM_QUANTIZER_ISA=baseline|avx2 selects a lower one).
const char* quantizer_isa();

// A df3 volume in memory: voxels as stored (big-endian bytes), without the header.
struct Df3 {
  std::array<int, 3> dims{0, 0, 0};
  int precision = 1;
  std::vector<std::uint8_t> voxels;  // dims product * precision bytes
  std::uint32_t at(int x, int y, int z) const;
};

std::array<std::uint8_t, 6> df3_header(const std::array<int, 3>& dims);  // dims must be 1..65535
// Writes header + voxels to path atomically (temporary file in the same directory, then rename),
// creating missing directories. Throws std::invalid_argument for bad dims/precision, std::runtime_error
// naming the file for I/O errors.
void write_df3(const std::string& path, const std::array<int, 3>& dims, int precision,
               const std::uint8_t* voxels);
// Reads a df3; the precision follows from the file size. Throws std::runtime_error naming the file.
Df3 read_df3(const std::string& path);

}  // namespace povstream::scene
