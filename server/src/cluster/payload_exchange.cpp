#include "payload_exchange.hpp"

#include <memory>

namespace povstream::server::cluster {

void put_payload(BytesWriter& out, const Payload& p, WithValues values) {
  out.put<std::int32_t>(p.rank);
  out.put<std::int32_t>(static_cast<std::int32_t>(p.kind));
  out.put<std::int32_t>(p.item);
  out.put<std::int32_t>(p.sub);
  out.put<std::int32_t>(p.patch);
  out.put<std::int32_t>(p.encoding);
  out.put<std::int32_t>(static_cast<std::int32_t>(p.type));
  out.put<std::int32_t>(p.components);
  out.put<std::uint8_t>(p.gridded ? 1 : 0);
  out.box(p.box);
  out.put<std::uint64_t>(p.records);
  const std::uint64_t n = values == WithValues::Yes ? p.bytes() : 0;
  out.put<std::uint8_t>(values == WithValues::Yes ? 1 : 0);
  out.put<std::uint64_t>(n);
  if (n) out.raw(p.data(), n);
}

std::vector<Payload> get_payloads(const Bytes& in) {
  std::vector<Payload> out;
  BytesReader r(in);
  while (!r.done()) {
    Payload p;
    p.rank = r.get<std::int32_t>();
    p.kind = static_cast<PayloadKind>(r.get<std::int32_t>());
    p.item = r.get<std::int32_t>();
    p.sub = r.get<std::int32_t>();
    p.patch = r.get<std::int32_t>();
    p.encoding = r.get<std::int32_t>();
    p.type = static_cast<ValueType>(r.get<std::int32_t>());
    p.components = r.get<std::int32_t>();
    p.gridded = r.get<std::uint8_t>() != 0;
    p.box = r.box();
    p.records = r.get<std::uint64_t>();
    const bool with_values = r.get<std::uint8_t>() != 0;
    const auto n = static_cast<std::size_t>(r.get<std::uint64_t>());
    // A message of its own (not a view into `in`): its values are aligned as a received one's are.
    if (with_values) p.bulk = std::make_shared<zmq::message_t>(r.take(n), n);
    out.push_back(std::move(p));
  }
  return out;
}

namespace {

Bytes pack(const std::vector<const Payload*>& mine, WithValues values) {
  Bytes b;
  BytesWriter w(b);
  for (const Payload* p : mine) put_payload(w, *p, values);
  return b;
}

std::vector<Payload> unpack_all(const std::vector<Bytes>& parts) {
  std::vector<Payload> out;
  for (const Bytes& part : parts)
    for (Payload& p : get_payloads(part)) out.push_back(std::move(p));
  return out;
}

}  // namespace

std::vector<Payload> gather_payloads(Comm& c, const std::vector<const Payload*>& mine, int root) {
  return unpack_all(c.gather(pack(mine, WithValues::Yes), root));
}

std::vector<std::vector<Payload>> allgather_payload_fields(Comm& c, const std::vector<const Payload*>& mine) {
  std::vector<std::vector<Payload>> out;
  for (const Bytes& part : c.allgather(pack(mine, WithValues::No))) out.push_back(get_payloads(part));
  return out;
}

std::uint64_t write_in_process_order(Comm& c, const std::string& path, const std::string& part,
                                     std::uint32_t* crc) {
  const auto size = static_cast<std::int64_t>(part.size());
  const std::int64_t at = c.exscan_sum(size), total = c.sum(size);
  const std::uint32_t file_crc = c.write_file(path, static_cast<std::uint64_t>(total),
                                              {FilePiece{static_cast<std::uint64_t>(at), part.data(), part.size()}});
  if (crc) *crc = file_crc;
  return static_cast<std::uint64_t>(total);
}

}  // namespace povstream::server::cluster
