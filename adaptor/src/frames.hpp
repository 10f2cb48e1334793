#pragma once
// Frame handling and the drop policy, for every kind of payload: which steps are frames, the one
// EndOfFrame per frame that counts the frame's Payload messages, the byte bound (`queue drop` or `queue
// block`), the counters and what the server confirmed. Producers (one per kind: densfield.hpp, ...)
// decide what to copy and describe it with a PayloadSpec; they never touch the wire or the counters.
//
// A producer's part of a frame, per payload:
//   if (frames.dropped()) skip;                   // a dropped frame copies nothing more
//   Bulk values = frames.reserve(bytes);          // the policy: empty if the frame is dropped now
//   if (!values.data()) skip;
//   copy once into values.data();                 // on the solver's thread, the only copy
//   frames.send(spec, std::move(values));         // header, hand-over, message count
#include <chrono>
#include <cstdint>
#include <string>
#include <utility>

#include "delivery.hpp"
#include "povstream.pb.h"
#include "povstream/adaptor.hpp"
#include "povstream/config/povray_config.hpp"
#include "sender.hpp"

namespace povstream::adaptor {

// One payload as its producer describes it; Frames adds the frame number.
struct PayloadSpec {
  wire::PayloadKind kind = wire::PAYLOAD_KIND_UNSPECIFIED;
  std::uint32_t item = 0;   // which object of its kind (DensField id, ...)
  std::uint32_t patch = 0;  // the producer's number for this piece, stable over the frames of a run
  wire::ValueType type = wire::VALUE_TYPE_UNSPECIFIED;
  std::uint32_t components = 1;
  const config::CellBox* box = nullptr;  // gridded payload: values for box->cells() * components
  std::uint64_t records = 0;             // record payload (box == nullptr): records * components values
  wire::Encoding encoding = wire::ENCODING_RAW;  // RAW, or a mask's (wire/cell_mask.hpp)
  std::uint32_t sub = 0;  // a part of the item, numbered as its kind says (a CellField's flag)
  // A mask payload's: the digest of its encoded bytes, and whether it is unchanged (no bulk: the server's
  // last whole mask of this piece stands, for kinds whose server entry keeps masks).
  struct Mask {
    std::uint64_t digest = 0;
    bool unchanged = false;
  } mask;
};

class Frames {
 public:
  Frames(const config::PovrayConfig& cfg, Sender& sender, const Delivery& delivery, std::uint64_t run_id,
         int rank, std::uint64_t config_digest);

  // True if `step` is written (step % spacing == 0): the frame is open until end().
  bool begin(std::int64_t step);
  bool open() const { return open_; }
  std::uint64_t number() const { return frame_; }
  // The number the next frame begun will have.
  std::uint64_t next_number() const { return next_frame_; }
  bool dropped() const { return dropped_; }

  // A buffer for one payload's values of `bytes`, if the queue policy lets it in; else the frame is
  // dropped (counted, warned) and the Bulk is empty.
  Bulk reserve(std::size_t bytes);
  // Sends one payload of the open frame: its header and `values` (from reserve) as one message.
  void send(const PayloadSpec& spec, Bulk values);
  // Sends the frame's EndOfFrame, dropped or not, so the server never waits for a frame that cannot
  // complete. Returns Dropped if any payload of it was.
  FrameStatus end();

  // Says how many messages ZeroMQ refused, when the count has reached a new power of two.
  void report_refused();
  // The Bye message: the last one of a rank.
  wire::Header bye() const;
  FrameStats stats() const;
  // Wall time of the adaptor's calls, added by the caller (the solver's cost).
  double& seconds() { return stats_.seconds; }

 private:
  AdaptorError error(const std::string& what) const;
  void drop(const std::string& why);
  std::uint64_t frames_delivered() const;

  const config::PovrayConfig& cfg_;
  Sender& sender_;
  const Delivery& delivery_;
  const int rank_;
  const std::uint64_t digest_;
  wire::Header bye_template_;

  bool open_ = false, dropped_ = false;
  bool waited_ = false;  // policy block: this frame has waited for room, until block_deadline_
  std::chrono::steady_clock::time_point block_deadline_{};
  std::uint64_t frame_ = 0, next_frame_ = 0;
  std::int64_t step_ = 0;
  std::uint32_t messages_ = 0;  // Payload messages of the open frame
  std::uint64_t refused_reported_ = 0;
  // Reused for every payload and end of frame: refilling a message keeps its allocations.
  wire::Header payload_header_, end_header_;
  FrameStats stats_{};
};

}  // namespace povstream::adaptor
