#pragma once
// Interpretation of raw values: numbers, vectors <a,b,c>, ranges a..b, the `L` lattice-unit marker,
// arithmetic (+ - * / parentheses, unary minus) on numbers and the variables 'domainX', 'domainY', 'domainZ'.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "povstream/config/parameter_file.hpp"

namespace povstream::config {

// What a parameter file's expressions can refer to.
struct Domain {
  std::array<int, 3> cells{0, 0, 0};  // interior cells in x, y, z (waLBerla: without ghost layers)
  double dx = 1.0;                    // physical size of a cell; values without `L` are divided by it
  SourceLocation where;               // find_domain(): the `domain` value it came from (line 0: not a file's)
  std::string key = "domain";         // find_domain(): that key (waLBerla's DomainSetup: `cells`, `cellsPerBlock`)
  SourceLocation dx_where;            // find_domain(): the `dx` value it came from (line 0: none, dx is 1)
  bool known() const { return cells[0] > 0 && cells[1] > 0 && cells[2] > 0; }
};

struct Vec3 {
  double x = 0, y = 0, z = 0;
  bool operator==(const Vec3& o) const { return x == o.x && y == o.y && z == o.z; }
};

// A number in lattice units. `L 'domainX'/2` is lattice units; a plain value is physical and divided by dx
// when `physical` is true (positions, extents); pure numbers (spacing, range of values) pass physical=false.
double eval_number(const Value& v, const Domain& d, bool physical = false);
long long eval_integer(const Value& v, const Domain& d);  // rejects fractions
Vec3 eval_vector(const Value& v, const Domain& d, bool physical = false);
struct Range {
  double lo = 0, hi = 0;
};
Range eval_range(const Value& v, const Domain& d, bool physical = false);
// An object's id, 0 .. 2^64 - 1 (object<id>_position in the scene). Its decimal digits are read exactly;
// an expression is computed as a number, so it must give a whole number below 2^53 (beyond it a number no
// longer holds every integer). Throws ConfigError for a negative, fractional or larger value.
std::uint64_t eval_id(const Value& v, const Domain& d);
// `digits` as the decimal digits of a uint64, exactly: nullopt if it is empty, holds anything but the digits
// 0-9, or is beyond 2^64 - 1 (then *too_large is set, if given).
std::optional<std::uint64_t> parse_uint64(std::string_view digits, bool* too_large = nullptr);
// A bare or quoted word; `quoted` tells which.
std::string eval_word(const Value& v, bool* quoted = nullptr);

}  // namespace povstream::config
