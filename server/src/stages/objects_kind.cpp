// The Objects kind on the wire: one record per rigid object a rank owns (wire/object_record.hpp), one
// payload per put_objects call. The Objects stage reads the records.
#include "../decode.hpp"
#include "../kind.hpp"

namespace povstream::server::kinds_builtin {
namespace {

std::string shape(std::uint32_t, Shape* out) {
  *out = Shape::Records;
  return "";
}

std::string placement(const RunConfig&, const Payload& p) {
  if (p.gridded) return "an Objects payload over a cell box (objects are records)";
  if (p.records > kMaxObjectRecords)
    return "an Objects payload of " + std::to_string(p.records) + " records (at most " +
           std::to_string(kMaxObjectRecords) + ")";
  return "";
}

}  // namespace

const Kind& objects() {
  static const Kind k{PayloadKind::Objects, wire::PAYLOAD_KIND_OBJECTS, "Objects", shape, false, placement,
                      nullptr, nullptr, nullptr};
  return k;
}

}  // namespace povstream::server::kinds_builtin
