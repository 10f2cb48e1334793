// Offline raw volume -> df3 conversion (`povstream df3`).
#include "povstream/scene/df3_tool.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "povstream/scene/atomic_file.hpp"

namespace povstream::scene {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

bool parse_double(const std::string& text, double& out) {
  const std::string t = trim(text);
  if (t.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size() && errno == 0 && std::isfinite(out);
}

const char* type_name(ValueType t) {
  return t == ValueType::Float32 ? "f32" : "f64";
}

// The largest |decoded code - value| over the values inside the range. One loop per value type and
// precision, with the decoding inline: this runs over every value, next to the vectorized quantizer.
template <class T, int P>
double max_error_p(const std::uint8_t* values, const std::uint8_t* codes, std::size_t n, const Quantizer& q) {
  const double lo = q.lo(), hi = q.hi();
  double worst = 0;
  for (std::size_t i = 0; i < n; ++i) {
    T v;
    std::memcpy(&v, values + i * sizeof(T), sizeof(T));
    const double f = v;
    std::uint32_t code = 0;
    for (int b = 0; b < P; ++b) code = (code << 8) | codes[i * P + b];
    const double err = f >= lo && f <= hi ? std::fabs(q.decode(code) - f) : 0.0;
    worst = err > worst ? err : worst;
  }
  return worst;
}

template <class T>
double max_error(const std::uint8_t* values, const std::uint8_t* codes, std::size_t n, const Quantizer& q) {
  switch (q.precision()) {
    case 1:
      return max_error_p<T, 1>(values, codes, n, q);
    case 2:
      return max_error_p<T, 2>(values, codes, n, q);
    default:
      return max_error_p<T, 4>(values, codes, n, q);
  }
}

// Raw values are little-endian; swap them on a big-endian host.
void from_little_endian(std::uint8_t* bytes, std::size_t n, std::size_t width) {
#if __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
  for (std::size_t i = 0; i < n; ++i) std::reverse(bytes + i * width, bytes + (i + 1) * width);
#else
  (void)bytes;
  (void)n;
  (void)width;
#endif
}

}  // namespace

std::array<int, 3> parse_dims(const std::string& text) {
  std::array<int, 3> d{0, 0, 0};
  std::stringstream ss(text);
  std::string part;
  int i = 0;
  while (std::getline(ss, part, ',')) {
    part = trim(part);
    char* end = nullptr;
    const long v = part.empty() ? 0 : std::strtol(part.c_str(), &end, 10);
    if (i >= 3 || part.empty() || end != part.c_str() + part.size() || v < 1 || v > 65535)
      throw std::invalid_argument("dims must be X,Y,Z with each 1..65535, not '" + text + "'");
    d[i++] = static_cast<int>(v);
  }
  if (i != 3) throw std::invalid_argument("dims must be X,Y,Z with each 1..65535, not '" + text + "'");
  return d;
}

ValueType parse_value_type(const std::string& text) {
  const std::string t = trim(text);
  if (t == "f32" || t == "float32" || t == "float") return ValueType::Float32;
  if (t == "f64" || t == "float64" || t == "double") return ValueType::Float64;
  throw std::invalid_argument("type must be f32 or f64, not '" + text + "'");
}

std::array<double, 2> parse_range(const std::string& text) {
  const auto dots = text.find("..");
  double lo = 0, hi = 0;
  if (dots == std::string::npos || !parse_double(text.substr(0, dots), lo) ||
      !parse_double(text.substr(dots + 2), hi))
    throw std::invalid_argument("range must be LO..HI with finite numbers, not '" + text + "'");
  if (!(lo < hi)) throw std::invalid_argument("range must have LO < HI, not '" + text + "'");
  return {lo, hi};
}

RawToDf3Stats raw_to_df3(const RawToDf3Options& o) {
  const Quantizer q(o.lo, o.hi, o.precision, o.interpolation);  // validates range and precision
  df3_header(o.dims);                                           // validates dims
  const std::size_t width = value_size(o.type);
  const std::uint64_t n = std::uint64_t(o.dims[0]) * std::uint64_t(o.dims[1]) * std::uint64_t(o.dims[2]);
  const std::uint64_t expected = n * width;

  std::ifstream in(o.in, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error(o.in + ": cannot open: " + std::strerror(errno));
  const std::uint64_t size = static_cast<std::uint64_t>(in.tellg());
  if (size != expected)
    throw std::runtime_error(o.in + ": size " + std::to_string(size) + " bytes does not match dims " +
                             std::to_string(o.dims[0]) + "," + std::to_string(o.dims[1]) + "," +
                             std::to_string(o.dims[2]) + " of " + type_name(o.type) + " (expected " +
                             std::to_string(expected) + " bytes)");
  in.seekg(0);

  RawToDf3Stats stats;
  stats.error_bound = q.error_bound();
  AtomicFile out(o.out);
  const auto header = df3_header(o.dims);
  out.write(header.data(), header.size());

  constexpr std::size_t kChunk = 1 << 16;  // values per read
  std::vector<double> raw(kChunk * width / sizeof(double));
  std::vector<std::uint8_t> codes(kChunk * std::size_t(o.precision));
  for (std::uint64_t done = 0; done < n;) {
    const std::size_t m = static_cast<std::size_t>(std::min<std::uint64_t>(kChunk, n - done));
    auto* bytes = reinterpret_cast<std::uint8_t*>(raw.data());
    in.read(reinterpret_cast<char*>(bytes), std::streamsize(m * width));
    if (!in) throw std::runtime_error(o.in + ": read failed after " + std::to_string(done) + " values");
    from_little_endian(bytes, m, width);
    stats += q.run(bytes, o.type, m, codes.data());
    const double e = o.type == ValueType::Float32 ? max_error<float>(bytes, codes.data(), m, q)
                                                  : max_error<double>(bytes, codes.data(), m, q);
    stats.max_abs_error = std::max(stats.max_abs_error, e);
    out.write(codes.data(), m * std::size_t(o.precision));
    done += m;
  }
  out.commit();
  stats.bytes_written = 6 + n * std::uint64_t(o.precision);
  return stats;
}

std::string describe(const RawToDf3Options& o, const RawToDf3Stats& s) {
  std::ostringstream ss;
  ss.precision(6);
  ss << o.out << ": " << o.dims[0] << "x" << o.dims[1] << "x" << o.dims[2] << " " << type_name(o.type)
     << " -> " << o.precision << "-byte df3 (" << s.bytes_written << " bytes); values " << s.values
     << ", nan " << s.nan << ", below " << s.below << ", above " << s.above << "; max abs error "
     << s.max_abs_error << " (bound " << s.error_bound << ")";
  return ss.str();
}

}  // namespace povstream::scene
