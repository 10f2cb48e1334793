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

class Quantizer {
 public:
  // Throws std::invalid_argument unless precision is 1, 2 or 4 and lo < hi (both finite).
  Quantizer(double lo, double hi, int precision);
  int precision() const { return precision_; }
  double lo() const { return lo_; }
  double hi() const { return hi_; }
  std::uint32_t max_code() const { return max_code_; }

  // Quantizes n contiguous values into n*precision big-endian bytes at dst. Any alignment; vectorized
  // (AVX-512/AVX2/SSE2 picked at run time). Rounding is exactly half up of t = (v - lo) * scale with
  // scale = (2^(8p)-1)/(hi-lo).
  QuantizeStats run(const void* src, ValueType type, std::size_t n, std::uint8_t* dst) const;
  // Quantizes a block of size[0]*size[1]*size[2] values, contiguous in src (x fastest, then y, then z),
  // into dst where consecutive x-rows start row_stride bytes apart and consecutive z-slices slice_stride
  // bytes apart: e.g. a patch into its place inside a stitched volume. Same bytes and counts as run() row
  // by row, but short rows are quantized together through a staging buffer (docs/BENCHMARKS.md §3).
  QuantizeStats run_box(const void* src, ValueType type, const std::array<int, 3>& size, std::uint8_t* dst,
                        std::size_t row_stride, std::size_t slice_stride) const;
  // The value POV-Ray's function returns for a code: lo + code/(2^(8p)-1) * (hi - lo). Inline: error
  // reports decode every value.
  double decode(std::uint32_t code) const {
    return lo_ + static_cast<double>(code) / static_cast<double>(max_code_) * (hi_ - lo_);
  }

 private:
  double lo_, hi_;
  int precision_;
  std::uint32_t max_code_;
  double scale_;       // (2^(8p)-1) / (hi - lo)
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
