#pragma once
// A rank as the server sees it, made by hand: a ZeroMQ DEALER that speaks wire v2 (proto/povstream.proto),
// so that the server's tests do not depend on the adaptor, and can send what no adaptor would.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "povstream.pb.h"
#include "povstream/config/povray_config.hpp"

namespace povstream::server::test {

class WireClient {
 public:
  WireClient(const std::string& endpoint, std::uint32_t rank, std::uint64_t run_id);
  wire::Header header() const;  // version, run id, rank

  void send(const wire::Header& h);
  void send(const wire::Header& h, const void* bulk, std::size_t bytes);
  void hello(std::uint32_t size, std::uint64_t digest);
  void config(const std::string& parameter_text, const std::array<int, 3>& domain, std::uint64_t digest);
  // A DensField payload of float64 values (x fastest).
  void densfield(std::uint64_t frame, std::uint32_t item, std::uint32_t patch, const config::CellBox& box,
                 const std::vector<double>& values);
  void end_of_frame(std::uint64_t frame, std::int64_t step, std::uint32_t messages, std::uint64_t digest,
                    bool dropped = false);
  void bye(std::uint64_t produced, std::uint64_t sent, std::uint64_t dropped);
  // The next message from the server (an Ack), or nothing within `limit`.
  std::optional<wire::Header> receive(std::chrono::milliseconds limit);

 private:
  zmq::context_t ctx_{1};
  zmq::socket_t dealer_;
  std::uint32_t rank_;
  std::uint64_t run_id_;
};

config::CellBox box(std::array<int, 3> lo, std::array<int, 3> hi);

}  // namespace povstream::server::test
