#pragma once
// Payloads between the server processes of one job: a compact serialisation of a Payload (its fields and,
// optionally, its values) into cluster::Bytes and back, so that a payload another process sent is again a
// Payload, its bulk a zmq::message_t of the bytes that arrived. The stages that gather what is small to
// process 0 (Objects' records, VectorField's samples) and the DensField's halo exchange share it.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "bytes_io.hpp"
#include "povstream/server/cluster/comm.hpp"
#include "povstream/server/frame.hpp"

namespace povstream::server::cluster {

enum class WithValues { No, Yes };

// A payload's fields, and its values when `values` says so, appended to `out`.
void put_payload(BytesWriter& out, const Payload& p, WithValues values);
// The payloads put_payload wrote into `in`, in order (bulk: a message of the values, or null without).
std::vector<Payload> get_payloads(const Bytes& in);

// Every process's `mine`, with their values, on `root` in process order (each process's in its order);
// nothing on the others. The frame's share is on each process; this is for what is small (records,
// strided samples).
std::vector<Payload> gather_payloads(Comm& c, const std::vector<const Payload*>& mine, int root);
// Every process's `mine`, without their values, on every process, by process: where the others' payloads
// lie (boxes, ranks, patches).
std::vector<std::vector<Payload>> allgather_payload_fields(Comm& c, const std::vector<const Payload*>& mine);

// One file at `path` of every process's `part`, in process order (process 0's first), written together
// (Comm::write_file, at offsets from an exclusive scan of the parts' sizes). Returns the file's size, and
// its CRC-32 in `crc` when given.
std::uint64_t write_in_process_order(Comm& c, const std::string& path, const std::string& part,
                                     std::uint32_t* crc = nullptr);

}  // namespace povstream::server::cluster
