// Interpretation of raw values: [L] number | vector <a,b,c> | range a..b, with + - * / ( ) and the
// variables 'domainX', 'domainY', 'domainZ'. Errors point at the offending character of the value.
#include "povstream/config/expression.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string>

#include "excerpt.hpp"
#include "lexer.hpp"

namespace povstream::config {

namespace {

struct Parsed {
  enum class Kind { Number, Vector, Range } kind = Kind::Number;
  bool lattice = false;  // the value started with the `L` marker
  double number = 0;
  Vec3 vector;
  Range range;
};

class ExpressionParser {
 public:
  ExpressionParser(const Value& v, const Domain& d) : v_(v), s_(v.text), d_(d) {}

  Parsed parse() {
    Parsed out;
    skip();
    // `L` is a marker only as a word of its own: `L 0..5`, `L<1,2,3>`, not the start of `Left`.
    if (peek() == 'L' && !detail::is_name_char(peek(1))) {
      out.lattice = true;
      ++pos_;
      skip();
    }
    if (at_end()) fail(pos_, out.lattice ? "expected a value after 'L'" : "expected a value");

    if (peek() == '<') {
      out.kind = Parsed::Kind::Vector;
      out.vector = vector();
    } else {
      const double first = expr();
      skip();
      if (range_dots()) {
        pos_ += 2;
        skip();
        if (at_end()) fail(pos_, "malformed range: expected a value after '..'");
        out.kind = Parsed::Kind::Range;
        out.range = {first, expr()};
        skip();
        if (range_dots()) fail(pos_, "malformed range: more than one '..' (expected a..b)");
      } else {
        out.number = first;
      }
    }
    skip();
    if (!at_end())
      fail(pos_, "unexpected " + found() + (peek() == ',' ? " (a vector is written <x,y,z>)" : ""));
    return out;
  }

 private:
  bool at_end() const { return pos_ >= s_.size(); }
  char peek(std::size_t ahead = 0) const { return pos_ + ahead < s_.size() ? s_[pos_ + ahead] : '\0'; }
  void skip() {
    while (!at_end() && detail::is_blank(peek())) ++pos_;
  }
  bool range_dots() const { return peek() == '.' && peek(1) == '.'; }
  std::string found() const {
    if (at_end()) return "end of value";
    const auto printable_ascii = [](char c) { return c > 0x20 && c < 0x7F; };
    if (!printable_ascii(peek())) return detail::describe_byte(peek());
    std::size_t n = 1;
    while (pos_ + n < s_.size() && printable_ascii(s_[pos_ + n]) && n < 12) ++n;
    return "'" + s_.substr(pos_, n) + "'";
  }
  [[noreturn]] void fail(std::size_t offset, const std::string& message) const {
    throw ConfigError(v_.at(offset), message);
  }

  Vec3 vector() {
    const std::size_t open = pos_++;
    double c[3] = {0, 0, 0};
    int n = 0;
    while (true) {
      skip();
      if (at_end()) fail(pos_, "malformed vector: expected '>' to close '<'");
      const double x = expr();
      if (n < 3) c[n] = x;
      ++n;
      skip();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      if (peek() == '>') {
        ++pos_;
        break;
      }
      if (at_end()) fail(pos_, "malformed vector: expected '>' to close '<'");
      fail(pos_, "malformed vector: expected ',' or '>', found " + found());
    }
    if (n != 3) fail(open, "malformed vector: expected 3 components <x,y,z>, found " + std::to_string(n));
    return {c[0], c[1], c[2]};
  }

  // expr := term (('+' | '-') term)*
  double expr() {
    double x = term();
    while (true) {
      skip();
      const char op = peek();
      if (op != '+' && op != '-') return x;
      const std::size_t at = pos_++;
      const double y = term();
      x = op == '+' ? x + y : x - y;
      finite(x, at);
    }
  }

  // term := unary (('*' | '/') unary)*
  double term() {
    double x = unary();
    while (true) {
      skip();
      const char op = peek();
      if (op != '*' && op != '/') return x;
      const std::size_t at = pos_++;
      const double y = unary();
      if (op == '*') {
        x *= y;
      } else {
        if (y == 0) fail(at, "division by zero");
        x /= y;
      }
      finite(x, at);
    }
  }

  // Every number is finite; arithmetic that leaves that range (infinity, and NaN after it) is an error at
  // the operator, not a value for a position, a count or the scene.
  void finite(double x, std::size_t at) const {
    if (!std::isfinite(x)) fail(at, "number out of range: the arithmetic overflows");
  }

  // unary := ('-' | '+')* primary; a loop, not recursion, so a long run of signs cannot overflow the stack
  double unary() {
    bool negative = false;
    while (true) {
      skip();
      if (peek() == '-') {
        negative = !negative;
      } else if (peek() != '+') {
        break;
      }
      ++pos_;
    }
    const double x = primary();
    return negative ? -x : x;
  }

  // primary := number | 'variable' | '(' expr ')'
  double primary() {
    skip();
    const char c = peek();
    if (c == '(') {
      const std::size_t open = pos_++;
      // Each '(' recurses through expr, term, unary and primary: bound it like the parser bounds blocks.
      if (++depth_ > kMaxNesting)
        fail(open, "too deeply nested: more than " + std::to_string(kMaxNesting) +
                       " parentheses inside each other (the limit)");
      const double x = expr();
      skip();
      if (peek() != ')') fail(at_end() ? open : pos_, "expected ')' to close '(', found " + found());
      ++pos_;
      --depth_;
      return x;
    }
    if (c == '\'') return variable();
    if ((c >= '0' && c <= '9') || (c == '.' && peek(1) >= '0' && peek(1) <= '9')) return number();
    fail(pos_, "expected a number, 'domainX', 'domainY', 'domainZ' or '(', found " + found());
  }

  double number() {
    const std::size_t start = pos_;
    auto digits = [&] {
      while (peek() >= '0' && peek() <= '9') ++pos_;
    };
    digits();
    // A '.' belongs to the number unless it starts the '..' of a range: `25..25`, `0.0..0.017`.
    if (peek() == '.' && peek(1) != '.') {
      ++pos_;
      digits();
    }
    if (peek() == 'e' || peek() == 'E') {
      std::size_t k = 1;
      if (peek(k) == '+' || peek(k) == '-') ++k;
      if (peek(k) >= '0' && peek(k) <= '9') {
        pos_ += k;
        digits();
      } else {
        fail(pos_, "malformed number: expected digits after the exponent 'e'");
      }
    }
    const std::string token = s_.substr(start, pos_ - start);
    const double x = std::strtod(token.c_str(), nullptr);
    if (!std::isfinite(x)) fail(start, "number out of range: " + detail::excerpt(token));
    return x;
  }

  double variable() {
    const std::size_t open = pos_++;
    const std::size_t close = s_.find('\'', pos_);
    if (close == std::string::npos) fail(open, "unterminated variable name: the quote ' is never closed");
    const std::string name = s_.substr(pos_, close - pos_);
    const std::string canon = canonical_name(name);
    int axis = -1;
    if (canon == "domainx") axis = 0;
    if (canon == "domainy") axis = 1;
    if (canon == "domainz") axis = 2;
    if (axis < 0)
      fail(open, "unknown variable '" + detail::excerpt(name) + "' (known: 'domainX', 'domainY', 'domainZ')");
    if (!d_.known())
      fail(open, "'" + detail::excerpt(name) + "' needs the domain size, which is not known here");
    pos_ = close + 1;
    return d_.cells[axis];
  }

  const Value& v_;
  const std::string& s_;
  const Domain& d_;
  std::size_t pos_ = 0;
  int depth_ = 0;  // parentheses open at pos_
};

const char* kind_name(Parsed::Kind k) {
  switch (k) {
    case Parsed::Kind::Number:
      return "a number";
    case Parsed::Kind::Vector:
      return "a vector";
    case Parsed::Kind::Range:
      return "a range";
  }
  return "?";
}

Parsed parse_as(const Value& v, const Domain& d, Parsed::Kind want, const char* expected) {
  Parsed p = ExpressionParser(v, d).parse();
  if (p.kind != want)
    throw ConfigError(v.where, std::string("expected ") + expected + ", found " + kind_name(p.kind) + " '" +
                                   detail::excerpt(v.text) + "'");
  return p;
}

// Physical values (no `L`) are converted to lattice units; a pure number passes physical=false.
double scale(const Parsed& p, const Domain& d, bool physical) {
  return physical && !p.lattice ? 1.0 / d.dx : 1.0;
}

}  // namespace

double eval_number(const Value& v, const Domain& d, bool physical) {
  const Parsed p = parse_as(v, d, Parsed::Kind::Number, "a number");
  return p.number * scale(p, d, physical);
}

long long eval_integer(const Value& v, const Domain& d) {
  const double x = eval_number(v, d, false);
  const double r = std::round(x);
  if (std::fabs(x - r) > 1e-9 * std::max(1.0, std::fabs(x)))
    throw ConfigError(v.where, "expected an integer, found '" + detail::excerpt(v.text) + "'");
  if (std::fabs(r) > 9.0e18)
    throw ConfigError(v.where, "integer out of range: '" + detail::excerpt(v.text) + "'");
  return static_cast<long long>(r);
}

std::optional<std::uint64_t> parse_uint64(std::string_view digits, bool* too_large) {
  if (too_large) *too_large = false;
  if (digits.empty() ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  std::uint64_t v = 0;
  const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), v);
  if (r.ec == std::errc::result_out_of_range) {
    if (too_large) *too_large = true;
    return std::nullopt;
  }
  if (r.ec != std::errc() || r.ptr != digits.data() + digits.size()) return std::nullopt;
  return v;
}

std::uint64_t eval_id(const Value& v, const Domain& d) {
  const std::string range = "an id is a whole number 0 .. 18446744073709551615 (2^64 - 1)";
  std::string_view t = v.text;
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  bool too_large = false;
  if (const auto id = parse_uint64(t, &too_large)) return *id;
  if (too_large)
    throw ConfigError(v.where, "id '" + detail::excerpt(v.text) + "' is beyond 2^64 - 1: " + range);
  // Not plain digits: an expression, computed in double.
  const double x = eval_number(v, d, false);
  if (!(x >= 0) || x != std::floor(x))
    throw ConfigError(v.where, range + ", found '" + detail::excerpt(v.text) + "'");
  if (x >= 9007199254740992.0)
    throw ConfigError(v.where, "id '" + detail::excerpt(v.text) +
                                   "' is computed beyond 2^53, where a number no longer holds every whole "
                                   "number: write the id's decimal digits");
  return static_cast<std::uint64_t>(x);
}

Vec3 eval_vector(const Value& v, const Domain& d, bool physical) {
  const Parsed p = parse_as(v, d, Parsed::Kind::Vector, "a vector <x,y,z>");
  const double k = scale(p, d, physical);
  return {p.vector.x * k, p.vector.y * k, p.vector.z * k};
}

Range eval_range(const Value& v, const Domain& d, bool physical) {
  const Parsed p = parse_as(v, d, Parsed::Kind::Range, "a range a..b");
  const double k = scale(p, d, physical);
  return {p.range.lo * k, p.range.hi * k};
}

std::string eval_word(const Value& v, bool* quoted) {
  if (quoted) *quoted = false;
  const std::string& s = v.text;
  if (s.empty()) throw ConfigError(v.where, "expected a value");
  if (s.front() != '"') return s;
  // The lexer guarantees the string is closed; find its end, skipping escapes.
  std::size_t i = 1;
  while (i < s.size() && s[i] != '"') i += s[i] == '\\' ? 2 : 1;
  if (i >= s.size()) throw ConfigError(v.where, "unterminated string");
  if (i + 1 != s.size()) throw ConfigError(v.at(i + 1), "unexpected text after the quoted string");
  if (quoted) *quoted = true;
  // Kept as written (escapes included): it goes back into POV-Ray's `#include "..."` unchanged.
  return s.substr(1, i - 1);
}

}  // namespace povstream::config
