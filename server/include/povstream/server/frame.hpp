#pragma once
// A frame as it travels through the server: the payloads of every rank, by kind of data, owned as
// received (the ZeroMQ messages themselves: no copy between the socket and the stage that writes them).
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "povstream/config/povray_config.hpp"

namespace povstream::server {
namespace cluster {
class Comm;
}

// What a payload is (the wire's PayloadKind). Each kind has one entry (server/src/kind.hpp, listed in
// kinds.cpp) and one stage that writes it (stage.hpp).
enum class PayloadKind { DensField = 1, CellField = 2, Objects = 3, Surface = 4, VectorField = 5 };
const char* kind_name(PayloadKind k);  // its entry's name: "DensField"

// The value types of the wire. Which ones a kind accepts is its stage's decision.
enum class ValueType { Float32, Float64, UInt8, UInt16, UInt32 };
std::size_t value_size(ValueType t);
const char* value_type_name(ValueType t);  // "float32", ..., "uint32"

struct Payload {
  int rank = 0;
  PayloadKind kind = PayloadKind::DensField;
  int item = 0;      // which object of its kind (DensField id, CellField id, ...)
  int sub = 0;       // a part of the item, numbered as its kind says (kind.hpp: a CellField's flag)
  int patch = 0;     // the rank's patch number for the item
  int encoding = 1;  // the wire's Encoding of the bulk: 1 RAW; masks 2 BITMASK or 3 RUNS (cell_mask.hpp)
  ValueType type = ValueType::Float32;
  int components = 1;         // values per cell or record
  bool gridded = true;        // box (true) or records (false)
  config::CellBox box;        // gridded: box.cells() * components values, x fastest (components innermost)
  std::uint64_t records = 0;  // record payloads: records * components values
  std::shared_ptr<zmq::message_t> bulk;  // the values, as received
  const void* data() const { return bulk->data(); }
  std::size_t bytes() const { return bulk ? bulk->size() : 0; }
};

struct CompleteFrame {
  std::uint64_t frame = 0;
  std::int64_t step = 0;
  // A frame closed by a timeout (a rank died or stopped sending) holds what arrived: complete = false,
  // ranks_heard < ranks. The manifest records both.
  int ranks = 0;        // ranks in the run (0: not filled in)
  int ranks_heard = 0;  // ranks whose part of the frame arrived whole
  bool complete = true;
  std::map<PayloadKind, std::vector<Payload>> payloads;  // by kind, in order of arrival
  const std::vector<Payload>& of(PayloadKind k) const;   // empty if none arrived
  std::size_t bytes() const;                             // of every payload's values
  // The server processes that write this frame together (`povstream serve` as an MPI job of K): this
  // process holds only its share of the ranks' payloads, and a stage exchanges what it needs of the
  // others' over it (docs/ARCHITECTURE.md, "Several server processes"). Null: the whole frame is here.
  cluster::Comm* comm = nullptr;
  cluster::Comm& processes() const;  // *comm, or cluster::self()
};

}  // namespace povstream::server
