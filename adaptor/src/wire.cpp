#include "wire.hpp"

namespace povstream::adaptor {

wire::Header make_header(std::uint64_t run_id, int rank) {
  wire::Header h;
  h.set_version(wire::VERSION_CURRENT);
  h.set_run_id(run_id);
  h.set_rank(static_cast<std::uint32_t>(rank));
  return h;
}

Bulk serialize(const wire::Header& header, Sender& sender) {
  Bulk b = sender.allocate(header.ByteSizeLong());
  header.SerializeWithCachedSizesToArray(b.data());
  return b;
}

std::uint64_t fnv1a(const std::string& bytes, std::uint64_t seed) {
  std::uint64_t h = seed;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace povstream::adaptor
