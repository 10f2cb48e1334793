// The registration list: every kind of data the server knows. A new kind adds its entry here (and its
// stage to default_stages(), stages/stages.cpp); nothing else in ingest or decode changes.
#include <stdexcept>

#include "kind.hpp"

namespace povstream::server {

namespace kinds_builtin {
const Kind& densfield();
const Kind& cellfield();
const Kind& objects();
const Kind& surface();
const Kind& vectorfield();
}  // namespace kinds_builtin

const std::vector<Kind>& kinds() {
  static const std::vector<Kind> all = {kinds_builtin::densfield(), kinds_builtin::cellfield(),
                                        kinds_builtin::objects(), kinds_builtin::surface(),
                                        kinds_builtin::vectorfield()};
  return all;
}

const Kind* find_kind(wire::PayloadKind w) {
  for (const Kind& k : kinds())
    if (k.wire == w) return &k;
  return nullptr;
}

const Kind& kind_of(PayloadKind id) {
  for (const Kind& k : kinds())
    if (k.id == id) return k;
  throw std::logic_error("a PayloadKind without an entry in kinds.cpp");
}

std::string known_kinds() {
  std::string out;
  for (const Kind& k : kinds()) {
    std::string name = wire::PayloadKind_Name(k.wire);
    const std::string prefix = "PAYLOAD_KIND_";
    if (name.rfind(prefix, 0) == 0) name = name.substr(prefix.size());
    out += (out.empty() ? "" : ", ") + name;
  }
  return out;
}

}  // namespace povstream::server
