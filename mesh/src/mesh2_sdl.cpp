#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "povstream/mesh/marching_cubes.hpp"

namespace povstream::mesh {
namespace {

// The text is produced in a buffer that stays in cache and handed to the sink in blocks: one append per
// line cost more than the formatting itself on meshes of millions of lines, and a file written block by
// block never holds the whole text (hundreds of MB) in memory.
class Out {
 public:
  static constexpr std::size_t kSize = 1 << 17;
  explicit Out(const Mesh2Sink& sink) : sink_(sink), buf_(new char[kSize]), p_(buf_.get()) {}
  // Room for at least 128 more bytes (the longest line is 3 * 31 + 6).
  char* room() {
    if (p_ > buf_.get() + kSize - 128) flush();
    return p_;
  }
  void done(char* p) { p_ = p; }
  void text(std::string_view t) {
    if (std::size_t(buf_.get() + kSize - p_) < t.size() + 128) flush();
    if (t.size() + 128 > kSize) return sink_(t);
    std::memcpy(p_, t.data(), t.size());
    p_ += t.size();
  }
  void flush() {
    if (p_ != buf_.get()) sink_(std::string_view(buf_.get(), std::size_t(p_ - buf_.get())));
    p_ = buf_.get();
  }

 private:
  const Mesh2Sink& sink_;
  std::unique_ptr<char[]> buf_;
  char* p_;
};

char* put_uint(char* p, std::uint64_t u) {
  char tmp[24];
  char* e = tmp + sizeof tmp;
  char* b = e;
  do {
    *--b = char('0' + u % 10);
    u /= 10;
  } while (u);
  std::memcpy(p, b, std::size_t(e - b));
  return p + (e - b);
}

// Fixed point: v rounded to `digits` decimals, computed as the integer round(v * 10^digits) and written as
// its integer part, a point and the decimals without trailing zeros ("12.5", "3", "-0.0625"). Integer
// formatting instead of a float-to-text conversion: the writer's cost was most of `povstream mesh`.
struct Fixed {
  int digits;
  std::uint64_t pow10;
  double scale;
  explicit Fixed(int d) : digits(d), pow10(1), scale(1) {
    for (int i = 0; i < d; ++i) pow10 *= 10, scale *= 10;
  }
  char* put(char* p, double v) const {
    const double s = v * scale;
    // |s| < 2^62: llrint is defined; the mesher's coordinates are below 2^28 and digits at most 9.
    if (!(std::abs(s) < 4.6e18))
      throw std::invalid_argument("mesh2_sdl: a coordinate " + std::to_string(v) + " cannot be written with " +
                                  std::to_string(digits) + " decimals");
    const long long q = std::llrint(s);
    std::uint64_t u = q < 0 ? std::uint64_t(-q) : std::uint64_t(q);
    if (q < 0) *p++ = '-';
    p = put_uint(p, u / pow10);
    std::uint64_t frac = u % pow10;
    if (frac) {
      int d = digits;
      while (frac % 10 == 0) frac /= 10, --d;
      *p++ = '.';
      for (char* q2 = p + d; q2 > p;) {
        *--q2 = char('0' + frac % 10);
        frac /= 10;
      }
      p += d;
    }
    return p;
  }
};

// Solver (x, y, z) -> POV-Ray <x, z, y>; one per line, no indentation (4 spaces on each of millions of
// lines were an eighth of the file).
template <class V>
char* put_vector(char* p, const V& v, const Fixed& f) {
  *p++ = '<';
  p = f.put(p, double(v[0]));
  *p++ = ',';
  p = f.put(p, double(v[2]));
  *p++ = ',';
  p = f.put(p, double(v[1]));
  *p++ = '>';
  return p;
}

void check_digits(int digits) {
  if (digits < 1 || digits > kMaxDigits)
    throw std::invalid_argument("mesh2_sdl: digits must be 1.." + std::to_string(kMaxDigits) + ", got " +
                                std::to_string(digits));
}

// Each item follows its own ",\n", so the items of parts written one after the other are the items of
// the whole.
template <class V>
void put_vectors(Out& out, const std::vector<V>& items, const Fixed& fixed) {
  char* p = out.room();
  for (const auto& v : items) {
    *p++ = ',';
    *p++ = '\n';
    out.done(p);
    p = put_vector(out.room(), v, fixed);
  }
  out.done(p);
}

void put_faces(Out& out, const std::vector<std::array<std::uint32_t, 3>>& triangles) {
  char* p = out.room();
  for (const auto& t : triangles) {
    *p++ = ',';
    *p++ = '\n';
    out.done(p);
    p = out.room();
    *p++ = '<';
    p = put_uint(p, t[0]);
    *p++ = ',';
    p = put_uint(p, t[1]);
    *p++ = ',';
    p = put_uint(p, t[2]);
    *p++ = '>';
  }
  out.done(p);
}

void put_items(Out& out, const Mesh& part, Mesh2Section section, const Fixed& fixed) {
  switch (section) {
    case Mesh2Section::Vertices:
      return put_vectors(out, part.vertices, fixed);
    case Mesh2Section::Normals:
      return put_vectors(out, part.normals, fixed);
    case Mesh2Section::Faces:
      return put_faces(out, part.triangles);
  }
}

}  // namespace

std::string mesh2_open(Mesh2Section section, std::uint64_t count) {
  static const char* const kOpen[] = {"mesh2 {\n  vertex_vectors {\n    ", "\n  }\n  normal_vectors {\n    ",
                                      "\n  }\n  face_indices {\n    "};
  std::string s = kOpen[static_cast<int>(section)];
  char buf[24];
  s.append(buf, put_uint(buf, count));
  return s;
}

std::string mesh2_close(std::string_view modifiers) {
  std::string s = "\n  }\n  inside_vector <";
  for (int k = 0; k < 3; ++k) {
    if (k) s += ", ";
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, kInsideVector[k]);
    s.append(buf, r.ptr);
  }
  s += ">\n";
  if (!modifiers.empty()) {
    s += "  ";
    s += modifiers;
    if (modifiers.back() != '\n') s += "\n";
  }
  s += "}\n";
  return s;
}

void write_mesh2_items(const Mesh& part, Mesh2Section section, int digits, const Mesh2Sink& sink) {
  check_digits(digits);
  Out out(sink);
  put_items(out, part, section, Fixed(digits));
  out.flush();
}

std::string mesh2_sdl(const Mesh& mesh, std::string_view modifiers, int digits) {
  std::string s;
  // Typical line lengths (the exact size is not known before writing): reserve once, never reallocate.
  const std::size_t vectors = mesh.vertices.size() * (mesh.normals.empty() ? 1 : 2);
  s.reserve(mesh.empty() ? 0
                         : 128 + vectors * (14 + 3 * std::size_t(std::clamp(digits, 0, kMaxDigits))) +
                               mesh.triangles.size() * 24 + modifiers.size());
  write_mesh2(mesh, modifiers, digits, [&s](std::string_view block) { s += block; });
  return s;
}

void write_mesh2(const Mesh& mesh, std::string_view modifiers, int digits, const Mesh2Sink& sink) {
  check_digits(digits);
  if (mesh.empty()) return;
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.vertices.size())
    throw std::invalid_argument("mesh2_sdl: " + std::to_string(mesh.normals.size()) + " normals for " +
                                std::to_string(mesh.vertices.size()) + " vertices");
  const Fixed fixed(digits);
  Out out(sink);
  for (const auto section : {Mesh2Section::Vertices, Mesh2Section::Normals, Mesh2Section::Faces}) {
    if (section == Mesh2Section::Normals && mesh.normals.empty()) continue;
    const std::uint64_t n = section == Mesh2Section::Faces ? mesh.triangles.size() : mesh.vertices.size();
    out.text(mesh2_open(section, n));
    put_items(out, mesh, section, fixed);
  }
  out.text(mesh2_close(modifiers));
  out.flush();
}

}  // namespace povstream::mesh
