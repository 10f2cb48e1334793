#include "decode.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "kind.hpp"
#include "povstream/wire/cell_mask.hpp"

namespace povstream::server {
namespace {

bool value_type(wire::ValueType t, ValueType* out) {
  switch (t) {
    case wire::VALUE_TYPE_FLOAT32:
      *out = ValueType::Float32;
      return true;
    case wire::VALUE_TYPE_FLOAT64:
      *out = ValueType::Float64;
      return true;
    case wire::VALUE_TYPE_UINT8:
      *out = ValueType::UInt8;
      return true;
    case wire::VALUE_TYPE_UINT16:
      *out = ValueType::UInt16;
      return true;
    case wire::VALUE_TYPE_UINT32:
      *out = ValueType::UInt32;
      return true;
    default:
      return false;
  }
}

constexpr std::uint32_t kMaxComponents = 1u << 10;  // values per cell or record

constexpr unsigned __int128 kMaxMaskCells = kMaxDomainCells;  // a mask piece beyond this is absurd

// A Mask payload: a selection mask (cell_mask.hpp) over the box, or, for a kind that keeps masks,
// `unchanged` and no bytes. Returns "" or the reason.
std::string check_mask_payload(const wire::Payload& w, const Kind& k, const Payload& p, unsigned __int128 cells,
                               const zmq::message_t& bulk) {
  const std::string kind = k.name;
  if (w.encoding() != wire::ENCODING_BITMASK && w.encoding() != wire::ENCODING_RUNS)
    return "a " + kind + " payload with encoding " + std::to_string(w.encoding()) + " (BITMASK or RUNS)";
  if (p.type != ValueType::UInt8 || p.components != 1)
    return "a " + kind + " payload of " + std::to_string(p.components) + " x " + value_type_name(p.type) +
           " (a selection mask is 1 x uint8)";
  if (cells > kMaxMaskCells) return "a " + kind + " payload with the absurd box " + p.box.str();
  if (w.unchanged() && !k.unchanged_masks) return "an unchanged " + kind + " mask (never sent so)";
  if (w.unchanged()) {
    if (bulk.size() != 0)
      return "an unchanged " + kind + " payload with " + std::to_string(bulk.size()) + " bytes (it has none)";
    return "";
  }
  const auto* data = bulk.data<std::uint8_t>();
  const std::string why = wire::check_cell_mask(w.encoding(), data, bulk.size(), std::size_t(cells));
  if (!why.empty()) return "a " + kind + " mask of box " + p.box.str() + ": " + why;
  if (wire::cell_mask_digest(w.encoding(), data, bulk.size()) != w.digest())
    return "a " + kind + " mask of box " + p.box.str() + " whose digest does not match its bytes";
  return "";
}

// A string that is printed in the log or written into a scene comment: no control characters (a line
// break would start a line of SDL, an escape sequence would rewrite the log's terminal).
bool printable(const std::string& s) {
  for (unsigned char c : s)
    if (c < 0x20 || c == 0x7f) return false;
  return true;
}

// A string for the log, cut and with control characters shown as '?'.
std::string shown(const std::string& s, std::size_t most = 64) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < most; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    out += c < 0x20 || c == 0x7f || c == '\'' ? '?' : s[i];
  }
  return s.size() > most ? out + "..." : out;
}

// A POV-Ray standard include as `#include "NAME"` names it: a relative path of plain characters, no ".."
// or "." component (POV-Ray would read a file outside its library path), no quote or backslash.
std::string include_name_problem(const std::string& name) {
  if (name.empty()) return "is empty";
  if (name.size() > kMaxPathBytes) return "is longer than " + std::to_string(kMaxPathBytes) + " bytes";
  if (name.front() == '/') return "is an absolute path";
  for (unsigned char c : name)
    if (!(std::isalnum(c) || c == '.' || c == '_' || c == '-' || c == '+' || c == '/'))
      return "holds the character " + std::to_string(int(c)) + " (a standard include is [A-Za-z0-9._+-/])";
  std::size_t start = 0;
  while (start <= name.size()) {
    const std::size_t end = std::min(name.find('/', start), name.size());
    const std::string part = name.substr(start, end - start);
    if (part.empty() || part == "." || part == "..")
      return "has the path component '" + part + "' (relative names below the library path only)";
    start = end + 1;
  }
  return "";
}

// Inline POV-Ray text of a vis type (texture, interior): object modifiers, never a directive. A '#'
// outside a string literal would start one (#declare, #include, #fopen, #end closing the scene's own
// #if): the text must not change the structure of the include it is pasted into. The parameter-file
// lexer already keeps its braces balanced and its strings closed.
std::string inline_sdl_problem(const std::string& text) {
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    if (c == '#') return "holds a directive ('#' at offset " + std::to_string(i) + ")";
    if (static_cast<unsigned char>(c) < 0x20 && c != '\n' && c != '\t' && c != '\r')
      return "holds the control character " + std::to_string(int(c));
  }
  if (in_string) return "holds an unterminated string";
  return "";
}

bool identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (unsigned char c : s)
    if (!(std::isalnum(c) || c == '_')) return false;
  return true;
}

bool finite(const config::Vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace

std::string hex(std::uint64_t v) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::string decode_header(const std::vector<zmq::message_t>& parts, wire::Header* h) {
  if (parts.size() < 2 || !h->ParseFromArray(parts[1].data(), static_cast<int>(parts[1].size())))
    return "header does not decode";
  if (h->version() != wire::VERSION_CURRENT) {
    // An older adaptor's records would be misread (version 2 sent an object's id as a float64): refused.
    const auto v = h->version();
    return "protocol version " + std::to_string(v) + ", this server speaks " +
           std::to_string(wire::VERSION_CURRENT) +
           (v > wire::VERSION_UNSPECIFIED && v < wire::VERSION_CURRENT
                ? " (an older povstream adaptor: rebuild the solver against this povstream, or serve it with "
                  "the povstream it was built with)"
            : v > wire::VERSION_CURRENT
                ? " (a newer povstream adaptor: serve it with the povstream it was built with)"
                : "");
  }
  return "";
}

// Checks a Payload header against its bulk part; fills `out` (all but the bulk). Returns "" or the reason.
std::string check_payload(const wire::Payload& w, const zmq::message_t& bulk, Payload* out) {
  const std::size_t bulk_bytes = bulk.size();
  if (w.kind() == wire::PAYLOAD_KIND_UNSPECIFIED) return "a payload without a kind";
  const Kind* k = find_kind(w.kind());
  if (!k)
    return "a payload of unknown kind " + std::to_string(w.kind()) + " (this server knows " + known_kinds() + ")";
  out->kind = k->id;
  const std::string a_kind =
      (std::string("AEIOU").find(k->name[0]) != std::string::npos ? "an " : "a ") + std::string(k->name);
  Shape shape = Shape::Grid;
  if (const std::string why = k->shape(w.sub(), &shape); !why.empty()) return a_kind + " payload " + why;
  const bool gridded = shape != Shape::Records, mask = shape == Shape::Mask;
  out->encoding = static_cast<int>(w.encoding());
  out->sub = static_cast<int>(w.sub());
  if (!mask && w.encoding() != wire::ENCODING_RAW)
    return a_kind + " payload with encoding " + std::to_string(w.encoding()) +
           " (this server reads RAW only)";
  if (!value_type(w.type(), &out->type))
    return a_kind + " payload with unknown value type " + std::to_string(w.type());
  if (w.components() < 1 || w.components() > kMaxComponents)
    return a_kind + " payload with " + std::to_string(w.components()) + " components per value (1 to " +
           std::to_string(kMaxComponents) + ")";
  if (w.item() > kMaxIndex) return a_kind + " payload for item " + std::to_string(w.item());
  if (w.patch() > kMaxIndex) return "patch number " + std::to_string(w.patch()) + " is absurd";
  out->item = static_cast<int>(w.item());
  out->patch = static_cast<int>(w.patch());
  out->components = static_cast<int>(w.components());
  out->gridded = gridded;
  unsigned __int128 values = 0;
  if (gridded) {
    if (w.extent_case() != wire::Payload::kBox)
      return a_kind + " payload without a cell box" +
             (w.extent_case() == wire::Payload::kRecords ? " (it has a record count)" : "");
    const auto& b = w.box();
    out->box.lo = {b.xlo(), b.ylo(), b.zlo()};
    out->box.hi = {b.xhi(), b.yhi(), b.zhi()};
    if (out->box.empty()) return a_kind + " payload with an empty box " + out->box.str();
    values = 1;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t extent = std::int64_t(out->box.hi[a]) - out->box.lo[a] + 1;
      // No domain is wider (check_config): such a box lies outside every run's, and its size would
      // overflow an int (CellBox counts cells in an int; a mask in run lengths is a few bytes over any box).
      if (extent > kMaxDomainAxis)
        return a_kind + " payload with the absurd box " + out->box.str() + " (more than " +
               std::to_string(kMaxDomainAxis) + " cells along an axis)";
      values *= static_cast<unsigned __int128>(extent);
    }
  } else {
    if (w.extent_case() != wire::Payload::kRecords) return a_kind + " payload without a record count";
    out->records = w.records();
    values = w.records();
    if (w.records() > std::uint64_t(kMaxDomainCells))
      return a_kind + " payload of " + std::to_string(w.records()) + " records (absurd: more than " +
             std::to_string(kMaxDomainCells) + ")";
  }
  if (mask) return check_mask_payload(w, *k, *out, values, bulk);
  const unsigned __int128 expect = values * w.components() * value_size(out->type);
  if (expect != bulk_bytes) {
    const std::string what = gridded ? "box " + out->box.str() : std::to_string(w.records()) + " records";
    const std::string need = expect > std::numeric_limits<std::uint64_t>::max()
                                 ? "more than 2^64"
                                 : std::to_string(std::uint64_t(expect));
    return a_kind + " payload (" + what + ", " + std::to_string(w.components()) + " x " +
           value_type_name(out->type) + ") has " + std::to_string(bulk_bytes) + " bytes, it needs " + need;
  }
  return "";
}

std::string check_hello(const wire::Header& h) {
  const std::uint32_t rank = h.rank(), size = h.hello().size();
  if (size == 0 || rank >= size)
    return "hello from rank " + std::to_string(rank) + " of " + std::to_string(size);
  if (size > static_cast<std::uint32_t>(std::numeric_limits<int>::max()))
    return "hello from rank " + std::to_string(rank) + " of a run of " + std::to_string(size) +
           " ranks, more than MPI can have";
  if (size > kMaxRanks)
    return "hello from rank " + std::to_string(rank) + " of a run of " + std::to_string(size) +
           " ranks, more than this server serves (" + std::to_string(kMaxRanks) + ")";
  const std::string& host = h.hello().host();
  if (host.size() > kMaxHostBytes)
    return "hello from rank " + std::to_string(rank) + " with a host name of " + std::to_string(host.size()) +
           " bytes (at most " + std::to_string(kMaxHostBytes) + ")";
  if (!printable(host))
    return "hello from rank " + std::to_string(rank) + " with control characters in its host name '" +
           shown(host) + "'";
  return "";
}

std::string check_config(const wire::Config& c) {
  if (c.domain_size() != 3)
    return "config with a domain of " + std::to_string(c.domain_size()) + " sizes (a 3-d domain has 3)";
  std::int64_t cells = 1;
  for (int a = 0; a < 3; ++a) {
    const std::int64_t n = c.domain(a);
    if (n < 1 || n > kMaxDomainAxis)
      return "config with the domain size " + std::to_string(n) + " along " + "xyz"[a] + " (1 to " +
             std::to_string(kMaxDomainAxis) + ")";
    cells *= n;
    if (cells > kMaxDomainCells)
      return "config with a domain of more than " + std::to_string(kMaxDomainCells) + " cells (" +
             std::to_string(c.domain(0)) + " x " + std::to_string(c.domain(1)) + " x " +
             std::to_string(c.domain(2)) + ")";
  }
  if (!(std::isfinite(c.dx()) && c.dx() > 0 && c.dx() <= kMaxDx))
    return "config with the cell size dx " + std::to_string(c.dx()) + " (finite, positive)";
  if (c.parameter_text().size() > kMaxParameterTextBytes)
    return "config with a parameter text of " + std::to_string(c.parameter_text().size()) +
           " bytes (at most " + std::to_string(kMaxParameterTextBytes) + ")";
  if (c.parameter_path().size() > kMaxPathBytes || !printable(c.parameter_path()))
    return "config with the parameter path '" + shown(c.parameter_path()) + "' (at most " +
           std::to_string(kMaxPathBytes) + " printable characters)";
  if (static_cast<std::size_t>(c.resources_size()) > kMaxResources)
    return "config with " + std::to_string(c.resources_size()) + " resources (at most " +
           std::to_string(kMaxResources) + ")";
  std::uint64_t bytes = 0;
  std::set<std::uint32_t> indices;
  for (const auto& r : c.resources()) {
    if (r.index() >= kMaxResources)
      return "config with resource index " + std::to_string(r.index()) + " (below " +
             std::to_string(kMaxResources) + ")";
    if (!indices.insert(r.index()).second)
      return "config with resource " + std::to_string(r.index()) + " twice";
    if (r.file().size() > kMaxPathBytes || !printable(r.file()))
      return "config with resource " + std::to_string(r.index()) + " named '" + shown(r.file()) +
             "' (at most " + std::to_string(kMaxPathBytes) + " printable characters)";
    bytes += r.content().size();
  }
  if (bytes > kMaxResourceBytes)
    return "config with " + std::to_string(bytes) + " bytes of resources (at most " +
           std::to_string(kMaxResourceBytes) + ")";
  return "";
}

std::string check_run(const RunConfig& run) {
  const config::PovrayConfig& c = run.povray;
  for (const config::Resource& r : c.resources) {
    if (r.standard) {
      if (const std::string why = include_name_problem(r.file); !why.empty())
        return "the standard include \"" + shown(r.file) + "\" (" + r.where.str() + ") " + why;
    } else if (r.file.size() > kMaxPathBytes || !printable(r.file)) {
      return "the resource '" + shown(r.file) + "' (" + r.where.str() +
             ") has control characters in its name (it is written into a comment of Globals.inc)";
    }
  }
  for (const auto& [id, v] : c.vistypes) {
    const std::pair<const char*, const std::string*> texts[] = {{"texture", &v.texture},
                                                                {"interior", &v.interior}};
    for (const auto& [name, text] : texts)
      if (const std::string why = inline_sdl_problem(*text); !why.empty())
        return "PovVisType " + std::to_string(id) + " (" + v.where.str() + "): its " + name + " " + why;
    if (!v.macro.empty() && !identifier(v.macro))
      return "PovVisType " + std::to_string(id) + " (" + v.where.str() + "): its macro '" + shown(v.macro) +
             "' is not an identifier";
  }
  for (const Kind& k : kinds())
    if (k.check_run)
      if (const std::string why = k.check_run(run); !why.empty()) return why;
  for (const config::Camera& cam : c.cameras) {
    bool ok = finite(cam.position) && finite(cam.look_at) && (!cam.sky || finite(*cam.sky)) &&
              (!cam.angle || std::isfinite(*cam.angle));
    for (const auto& l : cam.point_lights) ok = ok && finite(l.position) && finite(l.color);
    for (const auto& l : cam.area_lights)
      ok = ok && finite(l.position) && finite(l.lowerleft) && finite(l.topright) && finite(l.color) &&
           (!l.fade_distance || std::isfinite(*l.fade_distance)) &&
           (!l.fade_power || std::isfinite(*l.fade_power));
    if (!ok)
      return "camera " + std::to_string(cam.id) + " (" + cam.where.str() +
             ") has a value that is not finite (POV-Ray has no notation for it)";
  }
  return "";
}

std::string check_placement(const RunConfig& run, const Payload& p) {
  return kind_of(p.kind).placement(run, p);
}

std::string check_placements(const RunConfig& run, const CompleteFrame& f) {
  for (const auto& [kind, list] : f.payloads)
    for (const Payload& p : list) {
      const std::string why = check_placement(run, p);
      if (!why.empty()) return "rank " + std::to_string(p.rank) + ": " + why;
    }
  return "";
}

}  // namespace povstream::server
