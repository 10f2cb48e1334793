#pragma once
// A kind of data as ingest and decode know it: one entry per kind, each in its own file beside its
// stage (stages/<kind>_kind.cpp), all of them listed once in kinds.cpp. Decode asks an entry how a
// payload of the kind lays out its values and where it may lie; ingest asks it what to keep between a
// rank's messages. Neither names a kind. docs/ARCHITECTURE.md, "How to add a kind of data".
#include <memory>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "povstream.pb.h"
#include "povstream/server/frame.hpp"
#include "povstream/server/run.hpp"

namespace povstream::server {

// How a payload lays out its bulk part.
enum class Shape {
  Grid,     // raw values over a cell box: box.cells() * components, x fastest
  Mask,     // a selection mask over a cell box, encoded (wire/cell_mask.hpp)
  Records,  // raw records: records * components
};

// What ingest keeps of a kind between the messages of a run's ranks (a CellField's last whole mask of
// each piece, which an `unchanged` payload stands for). One per Ingest; called on the ingest thread.
class KindIngest {
 public:
  virtual ~KindIngest() = default;
  // Takes a payload that passed decode and placement: sets p.bulk, from `bulk` or from what it keeps.
  // Returns "" or why the payload's frame is discarded (naming the rank).
  virtual std::string take(const wire::Payload& w, zmq::message_t&& bulk, Payload& p) = 0;
};

struct Kind {
  PayloadKind id;
  wire::PayloadKind wire;
  const char* name;  // as the log and the scene name it: "DensField"
  // The shape of the kind's part `sub` (Payload::sub: what it numbers is the kind's), or why there is none.
  std::string (*shape)(std::uint32_t sub, Shape* out);
  // Whether a Mask payload may come `unchanged`: no bytes, the digest of a mask ingest keeps.
  bool unchanged_masks;
  // Where a decoded payload lies in the run's configuration: "" or the reason.
  std::string (*placement)(const RunConfig& run, const Payload& p);
  // The kind's rules on the run's configuration once parsed (check_run): "" or the reason; null: none.
  std::string (*check_run)(const RunConfig& run);
  // What ingest keeps of the kind; null: its payloads go into the frame as received.
  std::unique_ptr<KindIngest> (*make_ingest)();
  // How many items of the kind the configuration declares, for the log; null: the kind has no items.
  std::size_t (*configured)(const RunConfig& run);
};

// Every kind the server knows, in the order of their PayloadKind.
const std::vector<Kind>& kinds();
const Kind* find_kind(wire::PayloadKind w);  // null: a kind this server does not know
const Kind& kind_of(PayloadKind k);
std::string known_kinds();  // "DENSFIELD, CELLFIELD, ...": the wire's names, for an error message

}  // namespace povstream::server
