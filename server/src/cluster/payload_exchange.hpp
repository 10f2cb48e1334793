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

#include "povstream/server/cluster/comm.hpp"
#include "povstream/server/frame.hpp"

namespace povstream::server::cluster {

// Appends fixed-size values and byte runs to Bytes (host byte order: the processes of one job share it).
class BytesWriter {
 public:
  explicit BytesWriter(Bytes& out) : out_(out) {}
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    raw(&v, sizeof v);
  }
  void raw(const void* data, std::size_t n) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    out_.insert(out_.end(), p, p + n);
  }
  // n more bytes at the end, for the caller to fill.
  std::uint8_t* grow(std::size_t n) {
    out_.resize(out_.size() + n);
    return out_.data() + out_.size() - n;
  }
  void box(const config::CellBox& b) {
    for (int a = 0; a < 3; ++a) put<std::int32_t>(b.lo[a]);
    for (int a = 0; a < 3; ++a) put<std::int32_t>(b.hi[a]);
  }

 private:
  Bytes& out_;
};

// Reads what a BytesWriter wrote; throws std::runtime_error past the end (a process sent something else).
class BytesReader {
 public:
  explicit BytesReader(const Bytes& in) : in_(in) {}
  bool done() const { return at_ == in_.size(); }
  template <class T>
  T get() {
    T v;
    std::memcpy(&v, take(sizeof v), sizeof v);
    return v;
  }
  const std::uint8_t* take(std::size_t n) {
    if (n > in_.size() - at_) throw std::runtime_error("payload exchange: a message ends too early");
    const std::uint8_t* p = in_.data() + at_;
    at_ += n;
    return p;
  }
  config::CellBox box() {
    config::CellBox b;
    for (int a = 0; a < 3; ++a) b.lo[a] = get<std::int32_t>();
    for (int a = 0; a < 3; ++a) b.hi[a] = get<std::int32_t>();
    return b;
  }

 private:
  const Bytes& in_;
  std::size_t at_ = 0;
};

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
// (Comm::write_file, at offsets from an exclusive scan of the parts' sizes). Returns the file's size.
std::uint64_t write_in_process_order(Comm& c, const std::string& path, const std::string& part);

}  // namespace povstream::server::cluster
