#pragma once
// Typing one key of a povray block: its value as a number, vector, word or choice, with the key's name and
// place in every error (internal to povstream_config; each kind of block's parser uses them).
#include <array>
#include <string>
#include <vector>

#include "povstream/config/expression.hpp"
#include "povstream/config/parameter_file.hpp"
#include "povstream/config/povray_config.hpp"

namespace povstream::config::detail {

// Evaluation errors know the value but not the key; prefix the key so the message stands alone.
template <class F>
auto in_key(const Key& k, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const ConfigError& e) {
    throw ConfigError(e.where(), "in '" + k.name + "': " + e.message());
  }
}

[[noreturn]] void bad_value(const Key& k, const std::string& expected);
const Key& required(const Block& b, const char* name, const char* why);
double number(const Key& k, const Domain& d, bool physical = false);
int integer(const Key& k, const Domain& d, long long min = -2147483647LL);
Vec3 vector(const Key& k, const Domain& d, bool physical);
std::string word(const Key& k, bool* quoted = nullptr);
// Report section 3.2: a flag is on when present (`hollow false;` switches it off).
bool flag(const Block& b, const char* name);
// One of `options` (canonical names), else a ConfigError listing them.
std::string choice(const Key& k, const std::vector<const char*>& options);
bool is_identifier(const std::string& s);
// A lattice coordinate as the user would write it: 5, 2.5.
std::string num(double x);
// One axis of a box (DensField, CellField, VectorField: `kind` names it in messages): the range a..b covers
// cells max(round(a),1)..min(round(b),N). Returns whether the axis was given (else: the whole extent).
bool box_axis(const Block& b, const Domain& d, int axis, CellBox& box, std::vector<std::string>& warnings,
              const std::string& kind = "DensField");

// The box of a DensField, CellField or VectorField block (`kind`): its x, y and z axes resolved against the
// domain, whole_axis[a] set for an axis not given. Throws ConfigError without the domain's size.
void resolve_box(const Block& b, const Domain& d, const std::string& kind, CellBox& box,
                 std::array<bool, 3>& whole_axis, std::vector<std::string>& warnings);

}  // namespace povstream::config::detail
