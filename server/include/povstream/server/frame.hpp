#pragma once
// A frame as it travels through the server: the patches of every rank, owned as received (the
// ZeroMQ messages themselves: no copy between the socket and the quantizer).
#include <cstdint>
#include <memory>
#include <vector>
#include <zmq.hpp>

#include "povstream/config/povray_config.hpp"
#include "povstream/scene/df3.hpp"

namespace povstream::server {

struct PatchData {
  int rank = 0;
  int densfield = 0;
  int patch = 0;
  config::CellBox box;
  scene::ValueType type = scene::ValueType::Float32;
  std::shared_ptr<zmq::message_t> bulk;  // box.cells() values, x fastest
  const void* data() const { return bulk->data(); }
};

struct CompleteFrame {
  std::uint64_t frame = 0;
  std::int64_t step = 0;
  std::vector<PatchData> patches;
};

}  // namespace povstream::server
