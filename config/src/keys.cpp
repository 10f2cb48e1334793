// Typing one key of a povray block (keys.hpp).
#include "keys.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "excerpt.hpp"
#include "lexer.hpp"
#include "vocabulary.hpp"

namespace povstream::config::detail {

[[noreturn]] void bad_value(const Key& k, const std::string& expected) {
  throw ConfigError(k.value.where,
                    "in '" + k.name + "': expected " + expected + ", found '" + excerpt(k.value.text) + "'");
}

const Key& required(const Block& b, const char* name, const char* why) {
  const Key* k = b.find_key(name);
  if (!k) throw ConfigError(b.where, "'" + b.name + "' block without '" + name + "' (required: " + why + ")");
  return *k;
}

double number(const Key& k, const Domain& d, bool physical) {
  return in_key(k, [&] { return eval_number(k.value, d, physical); });
}

int integer(const Key& k, const Domain& d, long long min) {
  const long long v = in_key(k, [&] { return eval_integer(k.value, d); });
  if (v < min || v > 2147483647LL) bad_value(k, "an integer of at least " + std::to_string(min));
  return static_cast<int>(v);
}

Vec3 vector(const Key& k, const Domain& d, bool physical) {
  return in_key(k, [&] { return eval_vector(k.value, d, physical); });
}

std::string word(const Key& k, bool* quoted) {
  return in_key(k, [&] { return eval_word(k.value, quoted); });
}

// Report section 3.2: a flag is on when present. `hollow false;` is accepted too, so a flag can be
// switched off without deleting the line.
bool flag(const Block& b, const char* name) {
  const Key* k = b.find_key(name);
  if (!k) return false;
  const std::string v = canonical_name(k->value.text);
  if (v.empty() || v == "true" || v == "yes" || v == "on" || v == "1") return true;
  if (v == "false" || v == "no" || v == "off" || v == "0") return false;
  bad_value(*k, "no value (a flag such as '" + k->name + ";') or true/false");
}

std::string choice(const Key& k, const std::vector<const char*>& options) {
  const std::string v = canonical_name(word(k));
  std::string list;
  for (const char* o : options) {
    if (v == o) return v;
    list += (list.empty() ? "" : " or ") + std::string(o);
  }
  bad_value(k, list);
}

bool is_identifier(const std::string& s) {
  return !s.empty() && is_name_start(s[0]) && std::all_of(s.begin(), s.end(), is_name_char);
}

// A lattice coordinate as the user would write it: 5, 2.5.
std::string num(double x) {
  std::ostringstream o;
  o << x;
  return o.str();
}

// One axis of a DensField: the range a..b covers cells max(round(a),1)..min(round(b),N); cell 0 and
// cell N+1 are ghost layers, which is why `0..'domainX'` means the whole domain.
// Returns whether the axis was given.
bool box_axis(const Block& b, const Domain& d, int axis, CellBox& box, std::vector<std::string>& warnings,
              const std::string& kind) {
  static const char* const names[3] = {"x", "y", "z"};
  const int n = d.cells[axis];
  const Key* k = b.find_key(names[axis]);
  if (!k) {  // not given: the whole extent (docs/SCENE.md; `povstream check` prints it)
    box.lo[axis] = 1;
    box.hi[axis] = n;
    return false;
  }
  const Range r = in_key(*k, [&] { return eval_range(k->value, d, true); });
  // Checked before clamping: `5..2` is a slip of the pen, and "empty after clamping" would hide it.
  if (r.lo > r.hi)
    throw ConfigError(k->value.where, kind + " range " + std::string(names[axis]) + " " + num(r.lo) + ".." +
                                          num(r.hi) +
                                          " is reversed (the first bound is above the second); write " +
                                          names[axis] + " L " + num(r.hi) + ".." + num(r.lo));
  auto cell = [](double x) { return static_cast<int>(std::lround(std::clamp(x, -1e9, 1e9))); };
  const int lo = std::max(cell(r.lo), 1), hi = std::min(cell(r.hi), n);
  const std::string asked = std::to_string(cell(r.lo)) + ".." + std::to_string(cell(r.hi));
  const std::string domain = "1.." + std::to_string(n);
  if (lo > hi)
    throw ConfigError(k->value.where,
                      kind + " box is empty after clamping to the domain: " + std::string(names[axis]) + " " +
                          asked + " covers no cell of " + domain);
  if (cell(r.lo) < 0 || cell(r.hi) > n + 1)
    warnings.push_back(warning_at(k->value.where, kind + " " + std::string(names[axis]) + " " + asked +
                                                      " reaches beyond the domain; clamped to cells " +
                                                      std::to_string(lo) + ".." + std::to_string(hi)));
  box.lo[axis] = lo;
  box.hi[axis] = hi;
  return true;
}

void resolve_box(const Block& b, const Domain& d, const std::string& kind, CellBox& box,
                 std::array<bool, 3>& whole_axis, std::vector<std::string>& warnings) {
  if (!d.known()) throw ConfigError(b.where, kind + " needs the domain size to resolve its cells");
  for (int axis = 0; axis < 3; ++axis) whole_axis[axis] = !box_axis(b, d, axis, box, warnings, kind);
}

}  // namespace povstream::config::detail
