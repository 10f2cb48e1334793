#pragma once
// The server's side of the wire protocol (proto/povstream.proto, version 2), on the ingest thread:
// decodes and validates every message read from the ROUTER socket, gathers frames (FrameAssembler),
// hands complete frames on, and answers each rank with Acks on its own connection:
//   - after its Hello,
//   - after its Bye (bye = true, frames_received final; once rank 0's Config has come, since the rank's
//     digest is checked against it),
//   - in between at most every 250 ms while its EndOfFrames arrive, never per frame: a send wakes
//     ZeroMQ's I/O thread, which would cost ingest.
// A rank that dies or stops sending does not hold the run back (tick): every message of a rank (a
// Heartbeat too) says it is alive; silent for rank_timeout it is gone, and frames stop waiting for it
// until it sends again; a frame still not complete frame_timeout after its first message is closed with
// the parts that arrived whole. Such a frame is delivered marked incomplete (CompleteFrame::complete,
// ranks_heard) or discarded, by IngestOptions::write_incomplete, with a log line naming the missing ranks.
// A rank of the run saying Hello again (it reconnected) is accepted on its new connection, and rank 0's
// Config again with the run's digest is accepted and ignored.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>
#include <zmq.hpp>

#include "kind.hpp"
#include "povstream.pb.h"
#include "povstream/server/frame_assembler.hpp"
#include "povstream/server/ingest_options.hpp"
#include "povstream/server/run.hpp"

namespace povstream::server {

class Ingest {
 public:
  using Reject = std::function<void(const std::string& why)>;
  // A complete frame of a run whose configuration is known.
  using Deliver = std::function<void(std::shared_ptr<const RunConfig>, CompleteFrame)>;

  Ingest(zmq::socket_t& router, IngestOptions options, Reject reject, Deliver deliver);
  Ingest(zmq::socket_t& router, std::size_t max_pending, Reject reject, Deliver deliver)
      : Ingest(router, with_max_pending(max_pending), std::move(reject), std::move(deliver)) {}

  // One multipart message as the ROUTER socket read it: parts[0] is the sender's routing id.
  void handle(std::vector<zmq::message_t>& parts);
  // The same, its header already decoded (decode_header): the server reads the run id to find the run.
  void handle(const wire::Header& h, std::vector<zmq::message_t>& parts);
  // The ingest thread's clock: sends the Acks that are due, finds the ranks that went silent and closes
  // the frames that timed out. Cheap when nothing is due; call it after every batch of messages and when
  // idle (at least every few hundred ms: the timeouts are checked on it; a gap of more than a second
  // between two calls is time ingest could not read, and counts against no rank and no frame).
  void tick(std::chrono::steady_clock::time_point now);
  // The same (the server's loop calls it by this name).
  void send_due_acks(std::chrono::steady_clock::time_point now) { tick(now); }

  // A K-process job: what else this process's ingest reports besides delivered frames. `discarded`: a
  // frame given up here (empty: only because none of this share's ranks sent a whole part of it, which
  // another process's share may still have); `configured`: rank 0's Config accepted (server process 0).
  using Discarded = std::function<void(std::uint64_t frame, std::int64_t step, bool empty)>;
  using Configured = std::function<void(const wire::Header& config, std::shared_ptr<const RunConfig> run)>;
  void on_discarded(Discarded f) { on_discarded_ = std::move(f); }
  void on_configured(Configured f) { on_configured_ = std::move(f); }
  // A server process other than 0: the run's Config, which rank 0 sent to server process 0, and the
  // number of the run's ranks. Accepted as rank 0's own.
  void adopt_config(const wire::Header& config, std::uint32_t ranks);
  // A frame some other server process has: gathered here too (closed by its timeouts if this share sends
  // nothing of it).
  void expect(std::uint64_t frame);

  bool run_over() const;  // every rank of the run said Bye
  std::size_t pending() const { return assembler_.pending(); }
  std::size_t waiting() const { return waiting_.size(); }  // complete, waiting for the configuration
  std::uint64_t frames_discarded() const { return discarded_; }
  std::uint64_t misdirected() const { return misdirected_; }  // messages of ranks of another process
  std::uint64_t frames_incomplete() const { return incomplete_; }  // delivered marked incomplete
  std::size_t ranks_gone() const { return gone_; }                 // silent now (not counting Byes)

  static constexpr std::chrono::milliseconds kAckInterval{250};
  static constexpr std::chrono::milliseconds kCheckInterval{50};  // liveness and frame timeouts
  static constexpr std::chrono::milliseconds kStallGap{1000};     // a longer gap between ticks: a stall

 private:
  static IngestOptions with_max_pending(std::size_t n) {
    IngestOptions o;
    o.max_pending = n;
    return o;
  }
  struct Rank {
    std::string identity;                   // routing id of the connection its messages come from
    std::uint64_t digest = 0;               // Hello.config_digest
    bool rejected = false;                  // its configuration is not the run's: its frames are refused
    bool bye = false, bye_ack_due = false;  // its Bye's Ack waits for the run's Config
    std::uint64_t frames_received = 0, last_frame = 0;
    bool dirty = false;  // frames received since its last Ack
    std::chrono::steady_clock::time_point last_ack{};
    // Liveness: a message sets `heard` (no clock read per message); the next check stamps it.
    bool heard = true, gone = false;
    std::chrono::steady_clock::time_point last_heard{};
  };


  void dispatch(const wire::Header& h, std::vector<zmq::message_t>& parts);
  void on_hello(const wire::Header& h, std::uint32_t rank, const zmq::message_t& identity);
  void alive(std::uint32_t rank, Rank& r);  // a message of a gone rank: frames wait for it again
  void check_ranks(std::chrono::steady_clock::time_point now);
  void take_closed();  // the frames the assembler closed without every rank: delivered or discarded
  void on_config(const wire::Header& h, std::uint32_t rank);
  void on_payload(const wire::Header& h, std::uint32_t rank, std::vector<zmq::message_t>& parts);
  void on_end_of_frame(const wire::Header& h, std::uint32_t rank, Rank& r, const zmq::message_t& identity);
  void on_bye(const wire::Header& h, std::uint32_t rank, Rank& r);
  void refuse_rank(std::uint32_t rank, Rank& r);
  void deliver(CompleteFrame f);
  // Why a frame may not be delivered because a refused rank has data in it ("" if none has).
  std::string refused_data(const CompleteFrame& f) const;
  void discarded(std::uint64_t frame, std::int64_t step, const std::string& why, bool empty = false);
  void know_run(std::uint64_t run_id, std::uint32_t ranks);  // the first Hello, or an adopted Config
  int share_of(std::uint32_t rank) const;                    // the server process that takes the rank
  std::uint32_t share_count() const { return share_n_; }
  void send_ack(std::uint32_t rank, Rank& r, bool bye);

  zmq::socket_t& socket_;
  IngestOptions options_;
  FrameAssembler assembler_;
  std::size_t max_pending_;
  Reject reject_;
  Deliver deliver_;

  bool run_known_ = false, config_broken_ = false;
  std::uint64_t run_id_ = 0;
  std::uint32_t ranks_ = 0;
  std::uint32_t share_lo_ = 0, share_n_ = 0;  // the ranks this process takes: [share_lo_, share_lo_ + share_n_)
  std::size_t byes_ = 0;
  std::atomic<std::uint64_t> misdirected_{0};
  Discarded on_discarded_;
  Configured on_configured_;
  std::unordered_map<std::uint32_t, Rank> rank_;
  std::shared_ptr<const RunConfig> run_;
  std::vector<CompleteFrame> waiting_;  // complete before the configuration arrived
  // What the kinds keep between messages (kind.hpp: a CellField's last whole masks), by kind.
  std::map<PayloadKind, std::unique_ptr<KindIngest>> kept_;

  std::vector<std::uint32_t> dirty_;  // ranks with frames received since their last Ack
  std::chrono::steady_clock::time_point next_scan_{};
  // Liveness.
  bool ticked_ = false, run_stamped_ = false, absent_gone_ = false, all_silent_ = false;
  std::chrono::steady_clock::time_point last_tick_{}, next_check_{}, run_started_{};
  std::size_t gone_ = 0;  // ranks silent now (said hello, no Bye)
  std::atomic<std::uint64_t> discarded_{0}, incomplete_{0};
};

}  // namespace povstream::server
