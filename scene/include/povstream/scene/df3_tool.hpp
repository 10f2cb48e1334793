#pragma once
// Offline conversion of a raw volume to df3, what `povstream df3` runs:
//   povstream df3 --in FILE --dims X,Y,Z --type f32|f64 --range LO..HI --precision 1|2|4
//                 [--interpolation 0|1|2] --out FILE.df3
// The raw file holds X*Y*Z little-endian float32 or float64 values, x fastest, then y, then z (the df3
// order); it is quantized with the same Quantizer as the server's and written atomically.
#include <array>
#include <cstdint>
#include <string>

#include "povstream/scene/df3.hpp"

namespace povstream::scene {

struct RawToDf3Options {
  std::string in;                    // raw little-endian volume
  std::string out;                   // df3 to write
  std::array<int, 3> dims{0, 0, 0};  // 1..65535 each
  ValueType type = ValueType::Float32;
  double lo = 0.0, hi = 1.0;  // fmin, fmax (finite, lo < hi)
  int precision = 1;          // 1, 2 or 4
  // The DensField's interpolation the df3 is for (0, 1, 2): 2 leaves the tricubic headroom (df3.hpp),
  // so the df3 matches the server's for a DensField with `interpolation 2`.
  int interpolation = 0;
};

struct RawToDf3Stats : QuantizeStats {
  // Largest |decode(q) - f| over the values within [lo, hi] (the quantization error; clamped values and
  // NaN are reported by the counters instead). 0 if there were none.
  double max_abs_error = 0.0;
  // The bound that error keeps: (hi - lo) / (2 T), T = df3_top_code(p, interpolation) (2^(8p) - 1
  // unless interpolation 2).
  double error_bound = 0.0;
  std::uint64_t bytes_written = 0;  // df3 file size
};

// Throws std::invalid_argument for bad options and std::runtime_error naming the file for I/O problems,
// e.g. "in.raw: size 1000 bytes does not match dims 10,10,10 of f32 (expected 4000 bytes)".
RawToDf3Stats raw_to_df3(const RawToDf3Options& options);

// Parsers of the command line's values; they throw std::invalid_argument with the offending text.
std::array<int, 3> parse_dims(const std::string& text);  // "X,Y,Z"
ValueType parse_value_type(const std::string& text);     // "f32" | "f64" (also float32/float64/float/double)
std::array<double, 2> parse_range(const std::string& text);  // "LO..HI"

// One line of human-readable statistics, e.g. for the CLI to print.
std::string describe(const RawToDf3Options& options, const RawToDf3Stats& stats);

}  // namespace povstream::scene
