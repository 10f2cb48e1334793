#include "decode.hpp"

#include <cstdio>
#include <limits>

#include "povstream/wire/cell_mask.hpp"

namespace povstream::server {
namespace {

// The kinds the wire layer knows, and their shape: gridded (a cell box) or records. A kind's own rules
// (value types, components, ids) are its stage's.
bool payload_kind(wire::PayloadKind k, PayloadKind* kind, bool* gridded) {
  switch (k) {
    case wire::PAYLOAD_KIND_DENSFIELD:
      *kind = PayloadKind::DensField;
      *gridded = true;
      return true;
    case wire::PAYLOAD_KIND_CELLFIELD:
      *kind = PayloadKind::CellField;
      *gridded = true;
      return true;
    case wire::PAYLOAD_KIND_OBJECTS:  // one record per object (the Objects stage reads them)
      *kind = PayloadKind::Objects;
      *gridded = false;
      return true;
    case wire::PAYLOAD_KIND_SURFACE:  // masks over the block (gridded), band values and normals (records)
      *kind = PayloadKind::Surface;
      *gridded = true;
      return true;
    default:
      return false;
  }
}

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

constexpr std::uint32_t kMaxIndex = 1u << 20;       // item and patch numbers beyond this are absurd
constexpr std::uint32_t kMaxComponents = 1u << 10;  // values per cell or record

constexpr unsigned __int128 kMaxMaskCells = std::uint64_t(1)
                                            << 40;  // a CellField piece beyond this is absurd

// A CellField payload: a selection mask (cell_mask.hpp) of one flag over the box, or `unchanged` and no
// bytes. Returns "" or the reason.
std::string check_cell_mask_payload(const wire::Payload& w, const Payload& p, unsigned __int128 cells,
                                    const zmq::message_t& bulk) {
  const std::string kind = kind_name(p.kind);
  if (w.encoding() != wire::ENCODING_BITMASK && w.encoding() != wire::ENCODING_RUNS)
    return "a " + kind + " payload with encoding " + std::to_string(w.encoding()) + " (BITMASK or RUNS)";
  if (p.type != ValueType::UInt8 || p.components != 1)
    return "a " + kind + " payload of " + std::to_string(p.components) + " x " + value_type_name(p.type) +
           " (a selection mask is 1 x uint8)";
  if (w.sub() > kMaxIndex) return "a CellField payload for flag " + std::to_string(w.sub());
  if (cells > kMaxMaskCells) return "a " + kind + " payload with the absurd box " + p.box.str();
  if (w.unchanged() && p.kind != PayloadKind::CellField)
    return "an unchanged " + kind + " mask (never sent so)";
  if (w.unchanged()) {
    if (bulk.size() != 0)
      return "an unchanged CellField payload with " + std::to_string(bulk.size()) + " bytes (it has none)";
    return "";
  }
  const auto* data = bulk.data<std::uint8_t>();
  const std::string why = wire::check_cell_mask(w.encoding(), data, bulk.size(), std::size_t(cells));
  if (!why.empty()) return "a " + kind + " mask of box " + p.box.str() + ": " + why;
  if (wire::cell_mask_digest(w.encoding(), data, bulk.size()) != w.digest())
    return "a " + kind + " mask of box " + p.box.str() + " whose digest does not match its bytes";
  return "";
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
  if (h->version() != wire::VERSION_CURRENT)
    return "protocol version " + std::to_string(h->version()) + ", this server speaks " +
           std::to_string(wire::VERSION_CURRENT);
  return "";
}

// Checks a Payload header against its bulk part; fills `out` (all but the bulk). Returns "" or the reason.
std::string check_payload(const wire::Payload& w, const zmq::message_t& bulk, Payload* out) {
  const std::size_t bulk_bytes = bulk.size();
  if (w.kind() == wire::PAYLOAD_KIND_UNSPECIFIED) return "a payload without a kind";
  bool gridded = false;
  if (!payload_kind(w.kind(), &out->kind, &gridded))
    return "a payload of unknown kind " + std::to_string(w.kind()) +
           " (this server knows DENSFIELD, CELLFIELD, OBJECTS, SURFACE)";
  const char* kind = kind_name(out->kind);
  const std::string a_kind =
      (std::string("AEIOU").find(kind[0]) != std::string::npos ? "an " : "a ") + std::string(kind);
  // A Surface block's parts: its masks are gridded, its band values and normals records.
  if (out->kind == PayloadKind::Surface) {
    if (w.sub() > wire::SURFACE_PART_NORMALS)
      return "a Surface payload of unknown part " + std::to_string(w.sub()) + " (0 to 4: LIQUID to NORMALS)";
    gridded = w.sub() == wire::SURFACE_PART_LIQUID || w.sub() == wire::SURFACE_PART_BAND ||
              w.sub() == wire::SURFACE_PART_NORMAL_BAND;
  }
  const bool mask = out->kind == PayloadKind::CellField || (out->kind == PayloadKind::Surface && gridded);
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
    // CellBox counts cells per axis in an int; a mask in run lengths is a few bytes over any box.
    for (int a = 0; a < 3; ++a)
      if (std::int64_t(out->box.hi[a]) - out->box.lo[a] >= std::numeric_limits<int>::max())
        return a_kind + " payload with the absurd box " + out->box.str();
    values = 1;
    for (int a = 0; a < 3; ++a)
      values *= static_cast<unsigned __int128>(std::int64_t(out->box.hi[a]) - out->box.lo[a] + 1);
  } else {
    if (w.extent_case() != wire::Payload::kRecords) return a_kind + " payload without a record count";
    out->records = w.records();
    values = w.records();
  }
  if (mask) return check_cell_mask_payload(w, *out, values, bulk);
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

// Where a CellField payload lies in the run's configuration: its CellField, flag and box. "" or the reason.
std::string check_cellfield(const RunConfig& run, const Payload& p) {
  const auto& cfs = run.povray.cellfields;
  if (p.item < 0 || static_cast<std::size_t>(p.item) >= cfs.size())
    return "a payload for CellField " + std::to_string(p.item) + ", the configuration has " +
           std::to_string(cfs.size());
  const config::CellFieldSpec& cf = cfs[static_cast<std::size_t>(p.item)];
  if (p.sub < 0 || static_cast<std::size_t>(p.sub) >= cf.flags.size())
    return "a payload for flag " + std::to_string(p.sub) + " of CellField " + std::to_string(p.item) +
           ", which has " + std::to_string(cf.flags.size());
  if (!cf.box.contains(p.box))
    return "CellField " + std::to_string(p.item) + " payload box " + p.box.str() +
           " is not inside the CellField's " + cf.box.str();
  return "";
}

// Every CellField payload of a frame that was complete before the configuration came. "" or the reason.
std::string check_cellfields(const RunConfig& run, const CompleteFrame& f) {
  for (const Payload& p : f.of(PayloadKind::CellField)) {
    const std::string why = check_cellfield(run, p);
    if (!why.empty()) return "rank " + std::to_string(p.rank) + ": " + why;
  }
  return "";
}

}  // namespace povstream::server
