#include "povstream/server/frame.hpp"

#include "kind.hpp"

namespace povstream::server {

const char* kind_name(PayloadKind k) { return kind_of(k).name; }

std::size_t value_size(ValueType t) {
  switch (t) {
    case ValueType::Float32:
    case ValueType::UInt32:
      return 4;
    case ValueType::Float64:
      return 8;
    case ValueType::UInt8:
      return 1;
    case ValueType::UInt16:
      return 2;
  }
  return 0;
}

const char* value_type_name(ValueType t) {
  switch (t) {
    case ValueType::Float32:
      return "float32";
    case ValueType::Float64:
      return "float64";
    case ValueType::UInt8:
      return "uint8";
    case ValueType::UInt16:
      return "uint16";
    case ValueType::UInt32:
      return "uint32";
  }
  return "unknown type";
}

const std::vector<Payload>& CompleteFrame::of(PayloadKind k) const {
  static const std::vector<Payload> none;
  const auto it = payloads.find(k);
  return it == payloads.end() ? none : it->second;
}

std::size_t CompleteFrame::bytes() const {
  std::size_t n = 0;
  for (const auto& [kind, list] : payloads)
    for (const auto& p : list) n += p.bytes();
  return n;
}

}  // namespace povstream::server
