#pragma once
// The byte layout of what the server processes of one job send each other (payloads, a written frame's
// summary, the job's control messages): fixed-size values in host byte order (every process of a job runs
// the same executable on the same kind of node) and length-prefixed strings, read back with a check that
// the message is long enough.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "povstream/config/povray_config.hpp"
#include "povstream/server/cluster/comm.hpp"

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
  void str(const std::string& s) {
    put<std::uint64_t>(s.size());
    raw(s.data(), s.size());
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
    if (n > in_.size() - at_) throw std::runtime_error("a message between server processes ends too early");
    const std::uint8_t* p = in_.data() + at_;
    at_ += n;
    return p;
  }
  std::string str() {
    const auto n = get<std::uint64_t>();
    const auto* p = take(static_cast<std::size_t>(n));
    return std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(n));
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

}  // namespace povstream::server::cluster
