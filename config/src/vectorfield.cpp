// Typing of a `VectorField { ... }` block and the sample lattice it defines.
#include "vectorfield.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "keys.hpp"
#include "vocabulary.hpp"

namespace povstream::config {

std::array<int, 3> VectorFieldSpec::samples() const {
  if (box.empty()) return {0, 0, 0};
  std::array<int, 3> n{};
  for (int a = 0; a < 3; ++a) n[a] = (box.hi[a] - box.lo[a]) / stride + 1;
  return n;
}

CellBox VectorFieldSpec::sample_box() const {
  const auto n = samples();
  return CellBox{{1, 1, 1}, n};
}

CellBox VectorFieldSpec::samples_in(const CellBox& cells) const {
  const CellBox inside = box.intersect(cells);
  if (inside.empty()) return CellBox{};
  CellBox s;
  for (int a = 0; a < 3; ++a) {
    // The first sample at or after inside.lo, the last at or before inside.hi (both 1-based).
    s.lo[a] = (inside.lo[a] - box.lo[a] + stride - 1) / stride + 1;
    s.hi[a] = (inside.hi[a] - box.lo[a]) / stride + 1;
  }
  return s;  // empty when the block holds no sample along some axis
}

namespace detail {
namespace {

const Vocabulary kVectorField{
    "VectorField", {"x", "y", "z", "field", "stride", "range", "povvistype"}, {"glyphs", "streamlines"}};
const Vocabulary kGlyphs{"glyphs", {"scale", "radius"}, {}};
const Vocabulary kStreamlines{
    "streamlines", {"step", "length", "radius", "stop", "direction"}, {"line", "plane", "point"}};
const Vocabulary kSeedLine{"line", {"from", "to", "count"}, {}};
const Vocabulary kSeedPlane{"plane", {"from", "to", "count"}, {}};
const Vocabulary kSeedPoint{"point", {"at"}, {}};

// A frame's include holds a cone per glyph and a sphere per line point: beyond these POV-Ray's parse alone
// takes minutes a frame, so they are slips (a stride forgotten, a step too small), not settings.
constexpr double kMaxGlyphs = 1048576, kMaxLinePoints = 1e7;

std::string whole(double v) {
  return std::to_string(static_cast<long long>(std::ceil(v)));
}

// More seeds than this is a slip (a count of 1000 x 1000): each is a line of up to thousands of points.
constexpr std::size_t kMaxSeeds = 10000;

double positive(const Key& k, const Domain& d, bool physical, const char* what) {
  const double v = number(k, d, physical);
  if (!(v > 0) || !std::isfinite(v)) bad_value(k, what);
  return v;
}

int count(const Key& k, const Domain& d) {
  const int n = integer(k, d, 1);
  if (n > static_cast<int>(kMaxSeeds)) bad_value(k, "a count from 1 to " + std::to_string(kMaxSeeds));
  return n;
}

// `<n,m>`: two whole counts (a vector of two, which the expression language does not have).
std::array<int, 2> two_counts(const Key& k) {
  std::string t;
  for (char ch : k.value.text)
    if (ch != ' ' && ch != '\t') t += ch;
  const char* what = "two whole counts <n,m> of at least 1";
  if (t.size() < 5 || t.front() != '<' || t.back() != '>') bad_value(k, what);
  const std::size_t comma = t.find(',');
  if (comma == std::string::npos) bad_value(k, what);
  std::array<int, 2> out{};
  const std::string parts[2] = {t.substr(1, comma - 1), t.substr(comma + 1, t.size() - comma - 2)};
  for (int i = 0; i < 2; ++i) {
    const std::string& p = parts[i];
    if (p.empty() || p.size() > 5 || p.find_first_not_of("0123456789") != std::string::npos)
      bad_value(k, what);
    out[i] = std::stoi(p);
    if (out[i] < 1 || out[i] > static_cast<int>(kMaxSeeds)) bad_value(k, what);
  }
  return out;
}

void add_seed(std::vector<Vec3>& seeds, const Vec3& p, const Block& where) {
  if (seeds.size() >= kMaxSeeds)
    throw ConfigError(where.where, "streamlines: more than " + std::to_string(kMaxSeeds) + " seed points");
  seeds.push_back(p);
}

// `line { from A; to B; count N; }`: N points evenly from A to B (A alone when N is 1).
void line_seeds(const Block& b, const Domain& d, std::vector<Vec3>& seeds,
                std::vector<std::string>& warnings) {
  check_vocabulary(b, kSeedLine, warnings);
  const Vec3 a = vector(required(b, "from", "the line's first seed point"), d, true);
  const Vec3 z = vector(required(b, "to", "the line's last seed point"), d, true);
  const int n = count(required(b, "count", "how many seed points along the line"), d);
  for (int i = 0; i < n; ++i) {
    const double t = n == 1 ? 0.0 : static_cast<double>(i) / (n - 1);
    add_seed(seeds, {a.x + t * (z.x - a.x), a.y + t * (z.y - a.y), a.z + t * (z.z - a.z)}, b);
  }
}

// `plane { from A; to B; count <n,m>; }`: a grid over the axis-aligned rectangle with corners A and B (equal
// in exactly one coordinate, the plane's normal), n points along the first other axis, m along the second.
void plane_seeds(const Block& b, const Domain& d, std::vector<Vec3>& seeds,
                 std::vector<std::string>& warnings) {
  check_vocabulary(b, kSeedPlane, warnings);
  const Key& from = required(b, "from", "a corner of the seed rectangle");
  const Vec3 a = vector(from, d, true);
  const Vec3 z = vector(required(b, "to", "the opposite corner of the seed rectangle"), d, true);
  const Key& ck = required(b, "count", "seed points along the rectangle's two axes, e.g. <6,4>");
  const std::array<int, 2> cn = two_counts(ck);
  const double lo[3] = {a.x, a.y, a.z}, hi[3] = {z.x, z.y, z.z};
  int normal = -1, flat = 0;
  for (int ax = 0; ax < 3; ++ax)
    if (lo[ax] == hi[ax]) normal = ax, ++flat;
  if (flat != 1)
    throw ConfigError(
        from.value.where,
        "plane: 'from' and 'to' must be opposite corners of an axis-aligned rectangle (equal in "
        "exactly one coordinate, the plane's normal)");
  const int u = normal == 0 ? 1 : 0, v = normal == 2 ? 1 : 2;
  const int nu = cn[0], nv = cn[1];
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      double p[3] = {lo[0], lo[1], lo[2]};
      p[u] = lo[u] + (nu == 1 ? 0.0 : (hi[u] - lo[u]) * i / (nu - 1));
      p[v] = lo[v] + (nv == 1 ? 0.0 : (hi[v] - lo[v]) * j / (nv - 1));
      add_seed(seeds, {p[0], p[1], p[2]}, b);
    }
}

VectorFieldSpec::Streamlines streamlines(const Block& b, const Domain& d,
                                         std::vector<std::string>& warnings) {
  check_vocabulary(b, kStreamlines, warnings);
  VectorFieldSpec::Streamlines s;
  for (const Block& seed : b.blocks) {  // check_vocabulary let only line, plane and point through
    const std::string kind = canonical_name(seed.name);
    if (kind == "line") {
      line_seeds(seed, d, s.seeds, warnings);
    } else if (kind == "plane") {
      plane_seeds(seed, d, s.seeds, warnings);
    } else {
      check_vocabulary(seed, kSeedPoint, warnings);
      add_seed(s.seeds, vector(required(seed, "at", "the seed point"), d, true), seed);
    }
  }
  if (s.seeds.empty())
    throw ConfigError(b.where,
                      "streamlines without seeds (required: a 'line { from ..; to ..; count N; }', "
                      "'plane { from ..; to ..; count <n,m>; }' or 'point { at ..; }' block)");
  if (const Key* k = b.find_key("step")) s.step = positive(*k, d, true, "a positive step (cells)");
  if (const Key* k = b.find_key("length")) s.length = positive(*k, d, true, "a positive length (cells)");
  if (const Key* k = b.find_key("radius")) s.radius = positive(*k, d, true, "a positive tube radius (cells)");
  if (const Key* k = b.find_key("stop")) {
    s.stop = number(*k, d);
    if (!(s.stop >= 0) || !std::isfinite(s.stop)) bad_value(*k, "a speed of at least 0");
  }
  if (const Key* k = b.find_key("direction")) {
    const std::string v = choice(*k, {"forward", "backward", "both"});
    s.direction = v == "forward"    ? VectorFieldSpec::Direction::Forward
                  : v == "backward" ? VectorFieldSpec::Direction::Backward
                                    : VectorFieldSpec::Direction::Both;
  }
  return s;
}

}  // namespace

VectorFieldSpec vectorfield(const Block& b, const Domain& d, int id, const Key*& vistype_key,
                            std::vector<std::string>& warnings) {
  check_vocabulary(b, kVectorField, warnings);
  VectorFieldSpec s;
  s.id = id;
  s.where = b.where;
  resolve_box(b, d, "VectorField", s.box, s.whole_axis, warnings);
  const Key& f = required(b, "field", "the solver's vector field to show, e.g. FIELD_VELOCITY");
  s.field = word(f);
  if (!is_identifier(s.field)) bad_value(f, "a field identifier such as FIELD_VELOCITY");
  if (const Key* k = b.find_key("stride")) s.stride = integer(*k, d, 1);
  if (const Key* k = b.find_key("range")) {
    const Range r = in_key(*k, [&] { return eval_range(k->value, d, false); });
    if (!(r.lo >= 0 && r.lo < r.hi) || !std::isfinite(r.hi))
      bad_value(*k, "a range of speeds fmin..fmax with 0 <= fmin < fmax");
    s.range_lo = r.lo;
    s.range_hi = r.hi;
  }
  vistype_key = b.find_key("povvistype");
  if (vistype_key) s.povvistype = integer(*vistype_key, d);
  if (const Block* g = b.find_block("glyphs")) {
    check_vocabulary(*g, kGlyphs, warnings);
    VectorFieldSpec::Glyphs gl;
    if (const Key* k = g->find_key("scale")) gl.scale = positive(*k, d, false, "a positive length per speed");
    if (const Key* k = g->find_key("radius")) gl.radius = positive(*k, d, true, "a positive radius (cells)");
    s.glyphs = gl;
  }
  if (const Block* sl = b.find_block("streamlines")) s.streamlines = streamlines(*sl, d, warnings);
  if (!s.glyphs && !s.streamlines) s.glyphs = VectorFieldSpec::Glyphs{};  // glyphs unless told otherwise
  // The defaults that depend on the box, the stride and the range, resolved once here.
  if (s.glyphs && s.sample_box().cells() > kMaxGlyphs)
    throw ConfigError(b.find_block("glyphs") ? b.find_block("glyphs")->where : b.where,
                      "glyphs: " + whole(double(s.sample_box().cells())) + " samples, a cone each, above " +
                          whole(kMaxGlyphs) + ": a larger stride or a smaller box");
  if (s.glyphs) {
    if (s.glyphs->scale == 0) s.glyphs->scale = s.stride / s.range_hi;
    if (s.glyphs->radius == 0) s.glyphs->radius = s.stride / 4.0;
  }
  if (s.streamlines) {
    auto& l = *s.streamlines;
    if (l.length == 0) {
      const auto n = s.box.size();
      l.length = 2 * std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
    }
    if (l.stop == 0) l.stop = s.range_hi / 1000;
    const double points = double(l.seeds.size()) * (l.length / l.step + 1) *
                          (l.direction == VectorFieldSpec::Direction::Both ? 2 : 1);
    if (points > kMaxLinePoints)
      throw ConfigError(b.find_block("streamlines")->where,
                        "streamlines: up to " + whole(points) +
                            " points a frame (seeds x length / step), above " + whole(kMaxLinePoints) +
                            ": fewer seeds, a shorter length or a longer step");
    if (l.length / l.step > 1e6)
      throw ConfigError(b.find_block("streamlines")->where,
                        "streamlines: length / step is above a million steps per line");
  }
  return s;
}

}  // namespace detail
}  // namespace povstream::config
