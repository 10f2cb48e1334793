#include "ingest.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <limits>

#include "povstream/wire/cell_mask.hpp"

#ifndef POVSTREAM_VERSION
#define POVSTREAM_VERSION "unknown"
#endif

namespace povstream::server {
namespace {

std::string hex(std::uint64_t v) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

bool same(const std::string& s, const zmq::message_t& m) {
  return s.size() == m.size() && std::equal(s.begin(), s.end(), m.data<char>());
}

// The kinds the wire layer knows, and their shape: gridded (a cell box) or records. A kind's own rules
// (value types, components, ids) are its stage's.
bool payload_kind(wire::PayloadKind k, PayloadKind* kind, bool* gridded) {
  switch (k) {
    case wire::PAYLOAD_KIND_DENSFIELD:
      *kind = PayloadKind::DensField;
      *gridded = true;
      return true;
    case wire::PAYLOAD_KIND_CELLFIELD:
      *kind = PayloadKind::CellField;
      *gridded = true;
      return true;
    case wire::PAYLOAD_KIND_OBJECTS:  // one record per object (the Objects stage reads them)
      *kind = PayloadKind::Objects;
      *gridded = false;
      return true;
    default:
      return false;
  }
}

bool value_type(wire::ValueType t, ValueType* out) {
  switch (t) {
    case wire::VALUE_TYPE_FLOAT32:
      *out = ValueType::Float32;
      return true;
    case wire::VALUE_TYPE_FLOAT64:
      *out = ValueType::Float64;
      return true;
    case wire::VALUE_TYPE_UINT8:
      *out = ValueType::UInt8;
      return true;
    case wire::VALUE_TYPE_UINT16:
      *out = ValueType::UInt16;
      return true;
    case wire::VALUE_TYPE_UINT32:
      *out = ValueType::UInt32;
      return true;
    default:
      return false;
  }
}

constexpr std::uint32_t kMaxIndex = 1u << 20;       // item and patch numbers beyond this are absurd
constexpr std::uint32_t kMaxComponents = 1u << 10;  // values per cell or record

constexpr unsigned __int128 kMaxMaskCells = std::uint64_t(1)
                                            << 40;  // a CellField piece beyond this is absurd

// A CellField payload: a selection mask (cell_mask.hpp) of one flag over the box, or `unchanged` and no
// bytes. Returns "" or the reason.
std::string check_cell_mask_payload(const wire::Payload& w, const Payload& p, unsigned __int128 cells,
                                    const zmq::message_t& bulk) {
  if (w.encoding() != wire::ENCODING_BITMASK && w.encoding() != wire::ENCODING_RUNS)
    return "a CellField payload with encoding " + std::to_string(w.encoding()) + " (BITMASK or RUNS)";
  if (p.type != ValueType::UInt8 || p.components != 1)
    return std::string("a CellField payload of ") + std::to_string(p.components) + " x " +
           value_type_name(p.type) + " (a selection mask is 1 x uint8)";
  if (w.sub() > kMaxIndex) return "a CellField payload for flag " + std::to_string(w.sub());
  if (cells > kMaxMaskCells) return "a CellField payload with the absurd box " + p.box.str();
  if (w.unchanged()) {
    if (bulk.size() != 0)
      return "an unchanged CellField payload with " + std::to_string(bulk.size()) + " bytes (it has none)";
    return "";
  }
  const auto* data = bulk.data<std::uint8_t>();
  const std::string why = wire::check_cell_mask(w.encoding(), data, bulk.size(), std::size_t(cells));
  if (!why.empty()) return "a CellField mask of box " + p.box.str() + ": " + why;
  if (wire::cell_mask_digest(w.encoding(), data, bulk.size()) != w.digest())
    return "a CellField mask of box " + p.box.str() + " whose digest does not match its bytes";
  return "";
}

// Checks a Payload header against its bulk part; fills `out` (all but the bulk). Returns "" or the reason.
std::string check_payload(const wire::Payload& w, const zmq::message_t& bulk, Payload* out) {
  const std::size_t bulk_bytes = bulk.size();
  if (w.kind() == wire::PAYLOAD_KIND_UNSPECIFIED) return "a payload without a kind";
  bool gridded = false;
  if (!payload_kind(w.kind(), &out->kind, &gridded))
    return "a payload of unknown kind " + std::to_string(w.kind()) +
           " (this server knows DENSFIELD, CELLFIELD, OBJECTS)";
  const char* kind = kind_name(out->kind);
  const std::string a_kind =
      (std::string("AEIOU").find(kind[0]) != std::string::npos ? "an " : "a ") + std::string(kind);
  const bool mask = out->kind == PayloadKind::CellField;
  out->encoding = static_cast<int>(w.encoding());
  out->sub = static_cast<int>(w.sub());
  if (!mask && w.encoding() != wire::ENCODING_RAW)
    return a_kind + " payload with encoding " + std::to_string(w.encoding()) +
           " (this server reads RAW only)";
  if (!value_type(w.type(), &out->type))
    return a_kind + " payload with unknown value type " + std::to_string(w.type());
  if (w.components() < 1 || w.components() > kMaxComponents)
    return a_kind + " payload with " + std::to_string(w.components()) + " components per value (1 to " +
           std::to_string(kMaxComponents) + ")";
  if (w.item() > kMaxIndex) return a_kind + " payload for item " + std::to_string(w.item());
  if (w.patch() > kMaxIndex) return "patch number " + std::to_string(w.patch()) + " is absurd";
  out->item = static_cast<int>(w.item());
  out->patch = static_cast<int>(w.patch());
  out->components = static_cast<int>(w.components());
  out->gridded = gridded;
  unsigned __int128 values = 0;
  if (gridded) {
    if (w.extent_case() != wire::Payload::kBox)
      return a_kind + " payload without a cell box" +
             (w.extent_case() == wire::Payload::kRecords ? " (it has a record count)" : "");
    const auto& b = w.box();
    out->box.lo = {b.xlo(), b.ylo(), b.zlo()};
    out->box.hi = {b.xhi(), b.yhi(), b.zhi()};
    if (out->box.empty()) return a_kind + " payload with an empty box " + out->box.str();
    values = 1;
    for (int a = 0; a < 3; ++a)
      values *= static_cast<unsigned __int128>(std::int64_t(out->box.hi[a]) - out->box.lo[a] + 1);
  } else {
    if (w.extent_case() != wire::Payload::kRecords) return a_kind + " payload without a record count";
    out->records = w.records();
    values = w.records();
  }
  if (mask) return check_cell_mask_payload(w, *out, values, bulk);
  const unsigned __int128 expect = values * w.components() * value_size(out->type);
  if (expect != bulk_bytes) {
    const std::string what = gridded ? "box " + out->box.str() : std::to_string(w.records()) + " records";
    const std::string need = expect > std::numeric_limits<std::uint64_t>::max()
                                 ? "more than 2^64"
                                 : std::to_string(std::uint64_t(expect));
    return a_kind + " payload (" + what + ", " + std::to_string(w.components()) + " x " +
           value_type_name(out->type) + ") has " + std::to_string(bulk_bytes) + " bytes, it needs " + need;
  }
  return "";
}

// Where a CellField payload lies in the run's configuration: its CellField, flag and box. "" or the reason.
std::string check_cellfield(const RunConfig& run, const Payload& p) {
  const auto& cfs = run.povray.cellfields;
  if (p.item < 0 || static_cast<std::size_t>(p.item) >= cfs.size())
    return "a payload for CellField " + std::to_string(p.item) + ", the configuration has " +
           std::to_string(cfs.size());
  const config::CellFieldSpec& cf = cfs[static_cast<std::size_t>(p.item)];
  if (p.sub < 0 || static_cast<std::size_t>(p.sub) >= cf.flags.size())
    return "a payload for flag " + std::to_string(p.sub) + " of CellField " + std::to_string(p.item) +
           ", which has " + std::to_string(cf.flags.size());
  if (!cf.box.contains(p.box))
    return "CellField " + std::to_string(p.item) + " payload box " + p.box.str() +
           " is not inside the CellField's " + cf.box.str();
  return "";
}

// Every CellField payload of a frame that was complete before the configuration came. "" or the reason.
std::string check_cellfields(const RunConfig& run, const CompleteFrame& f) {
  for (const Payload& p : f.of(PayloadKind::CellField)) {
    const std::string why = check_cellfield(run, p);
    if (!why.empty()) return "rank " + std::to_string(p.rank) + ": " + why;
  }
  return "";
}

}  // namespace

Ingest::Ingest(zmq::socket_t& router, std::size_t max_pending, Reject reject, Deliver deliver)
    : socket_(router),
      assembler_(max_pending),
      max_pending_(max_pending),
      reject_(std::move(reject)),
      deliver_(std::move(deliver)),
      server_name_(std::string("povstream serve ") + POVSTREAM_VERSION + " (protocol " +
                   std::to_string(wire::VERSION_CURRENT) + ")") {}

void Ingest::handle(std::vector<zmq::message_t>& parts) {
  wire::Header h;
  if (parts.size() < 2 || !h.ParseFromArray(parts[1].data(), static_cast<int>(parts[1].size())))
    return reject_("header does not decode");
  if (h.version() != wire::VERSION_CURRENT)
    return reject_("protocol version " + std::to_string(h.version()) + ", this server speaks " +
                   std::to_string(wire::VERSION_CURRENT));
  const std::uint32_t rank = h.rank();
  if (h.has_hello()) return on_hello(h, rank, parts[0]);
  if (!run_known_ || h.run_id() != run_id_)
    return reject_("message from rank " + std::to_string(rank) + " of run " + hex(h.run_id()) +
                   " that has not said hello");
  if (rank >= ranks_)
    return reject_("rank " + std::to_string(rank) + " of a run of " + std::to_string(ranks_));
  const auto it = rank_.find(rank);
  if (it == rank_.end()) return reject_("rank " + std::to_string(rank) + " has not said hello");
  Rank& r = it->second;
  if (h.has_bye()) return on_bye(h, rank, r);  // also from a refused rank: the run can still end
  if (r.rejected)
    return reject_("rank " + std::to_string(rank) + " runs another configuration (digest " + hex(r.digest) +
                   ", the run's is " + hex(run_ ? run_->digest : 0) + ")");
  if (h.has_config()) return on_config(h, rank);
  if (h.has_payload()) return on_payload(h, rank, parts);
  if (h.has_end_of_frame()) return on_end_of_frame(h, rank, r, parts[0]);
  if (h.has_ack()) return reject_("an Ack from rank " + std::to_string(rank) + " (Acks go to the ranks)");
  reject_("message from rank " + std::to_string(rank) + " without a body");
}

void Ingest::on_hello(const wire::Header& h, std::uint32_t rank, const zmq::message_t& identity) {
  const std::uint32_t size = h.hello().size();
  if (size == 0 || rank >= size)
    return reject_("hello from rank " + std::to_string(rank) + " of " + std::to_string(size));
  if (size > static_cast<std::uint32_t>(std::numeric_limits<int>::max()))
    return reject_("hello from rank " + std::to_string(rank) + " of a run of " + std::to_string(size) +
                   " ranks, more than MPI can have");
  if (!run_known_) {
    run_known_ = true;
    run_id_ = h.run_id();
    ranks_ = size;
    assembler_.set_ranks(static_cast<int>(size));
    spdlog::info("run {}: {} ranks", hex(run_id_), size);
  } else if (h.run_id() != run_id_) {
    return reject_("hello from run " + hex(h.run_id()) + " while serving run " + hex(run_id_) +
                   " (one run per server)");
  } else if (size != ranks_) {
    return reject_("rank " + std::to_string(rank) + " says the run has " + std::to_string(size) +
                   " ranks, not " + std::to_string(ranks_));
  }
  Rank& r = rank_[rank];
  r.identity.assign(identity.data<char>(), identity.size());
  r.digest = h.hello().config_digest();
  spdlog::debug("hello from rank {} ({} pid {})", rank, h.hello().host(), h.hello().pid());
  if (run_ && !r.rejected && r.digest != run_->digest) refuse_rank(rank, r);
  send_ack(rank, r, false);
}

void Ingest::on_config(const wire::Header& h, std::uint32_t rank) {
  if (rank != 0) return reject_("config from rank " + std::to_string(rank) + " (only rank 0 sends it)");
  if (run_ || config_broken_) return reject_("a second config from rank 0 (a run has one configuration)");
  const auto& c = h.config();
  if (c.domain_size() != 3) return reject_("config without a 3-d domain");
  std::map<int, std::string> res;
  for (const auto& r : c.resources()) res[static_cast<int>(r.index())] = r.content();
  try {
    run_ = make_run_config(run_id_, c.config_digest(), c.parameter_path(), c.parameter_text(),
                           {c.domain(0), c.domain(1), c.domain(2)}, c.dx(), std::move(res));
  } catch (const std::exception& e) {
    config_broken_ = true;
    spdlog::error("the run's configuration is unusable, its frames are discarded: {}", e.what());
    for (auto& [n, r] : rank_)
      if (r.bye_ack_due) {
        r.bye_ack_due = false;
        send_ack(n, r, true);
      }
    return;
  }
  spdlog::info("configuration {}: {} DensField(s), {} CellField(s), {} camera(s), {} resource(s), layout {}",
               c.parameter_path(), run_->povray.densfields.size(), run_->povray.cellfields.size(),
               run_->povray.cameras.size(), run_->povray.resources.size(),
               run_->povray.layout == config::Layout::Seamless ? "seamless" : "patches");
  // Ranks that said hello before the configuration came: the same digest, or their frames are refused.
  for (auto& [n, r] : rank_)
    if (!r.rejected && r.digest != run_->digest) refuse_rank(n, r);
  for (auto& [n, r] : rank_)
    if (r.bye_ack_due) {
      r.bye_ack_due = false;
      send_ack(n, r, true);
    }
  std::vector<CompleteFrame> ready;
  ready.swap(waiting_);
  for (auto& f : ready) {
    bool foreign = false;
    for (const auto& [kind, list] : f.payloads)
      for (const auto& p : list) {
        const auto it = rank_.find(static_cast<std::uint32_t>(p.rank));
        foreign = foreign || (it != rank_.end() && it->second.rejected);
      }
    const std::string bad = foreign ? "" : check_cellfields(*run_, f);
    if (foreign)
      discarded(f.frame, f.step, "it holds data of a rank that runs another configuration");
    else if (!bad.empty())
      discarded(f.frame, f.step, bad);
    else
      deliver_(run_, std::move(f));
  }
}

void Ingest::refuse_rank(std::uint32_t rank, Rank& r) {
  r.rejected = true;
  r.frames_received = r.last_frame = 0;  // what it sent before the Config came is not delivered either
  spdlog::error(
      "rank {} runs another configuration (digest {:016x}, the run's Config says {:016x}): its frames are "
      "refused, and no frame of this run can complete without it",
      rank, r.digest, run_->digest);
  for (std::uint64_t f : assembler_.frames_of(static_cast<int>(rank)))
    if (assembler_.discard(f))
      discarded(f, 0, "it holds data of rank " + std::to_string(rank) + ", which runs another configuration");
}

void Ingest::on_payload(const wire::Header& h, std::uint32_t rank, std::vector<zmq::message_t>& parts) {
  const auto& w = h.payload();
  if (parts.size() != 3)
    return reject_("payload of frame " + std::to_string(w.frame()) + " from rank " + std::to_string(rank) +
                   " with " + std::to_string(parts.size() - 2) + " bulk parts, expected 1");
  Payload p;
  p.rank = static_cast<int>(rank);
  const std::string why = check_payload(w, parts[2], &p);
  if (!why.empty())
    return reject_("payload of frame " + std::to_string(w.frame()) + " from rank " + std::to_string(rank) +
                   ": " + why);
  if (p.kind == PayloadKind::CellField) {
    if (run_) {
      const std::string bad = check_cellfield(*run_, p);
      if (!bad.empty()) {
        if (assembler_.discard(w.frame()))
          discarded(w.frame(), 0, "rank " + std::to_string(rank) + ": " + bad);
        return;
      }
    }
    // Static geometry: an unchanged mask is the last whole one of the same piece, put into the frame here
    // so that the stages see a whole mask in every payload.
    Mask& m = masks_[MaskKey{p.rank, p.item, p.sub, p.patch}];
    if (!w.unchanged()) {
      m = Mask{p.box, p.encoding, w.digest(), std::make_shared<zmq::message_t>(std::move(parts[2]))};
    } else if (!m.bulk || m.digest != w.digest() || !(m.box == p.box)) {
      const std::string have = !m.bulk ? "none (the server attached after it was sent?)"
                                       : "one of digest " + hex(m.digest) + " over " + m.box.str();
      if (assembler_.discard(w.frame()))
        discarded(w.frame(), 0,
                  "rank " + std::to_string(rank) + "'s CellField " + std::to_string(p.item) + " flag " +
                      std::to_string(p.sub) + " patch " + std::to_string(p.patch) +
                      " is unchanged from mask " + hex(w.digest()) + " over " + p.box.str() +
                      ", and the last mask this server has is " + have +
                      "; the adaptor sends it whole again within " + std::to_string(wire::kFullMaskEvery) +
                      " frames");
      return;
    }
    p.encoding = m.encoding;
    p.bulk = m.bulk;
    assembler_.add_payload(w.frame(), std::move(p));
    log_abandoned();
    return;
  }
  p.bulk = std::make_shared<zmq::message_t>(std::move(parts[2]));
  assembler_.add_payload(w.frame(), std::move(p));
  log_abandoned();
}

void Ingest::on_end_of_frame(const wire::Header& h, std::uint32_t rank, Rank& r,
                             const zmq::message_t& identity) {
  const auto& e = h.end_of_frame();
  // Compared with the run's digest, or before rank 0's Config came with the rank's Hello (which is
  // compared with the Config when it comes).
  const std::uint64_t digest = run_ ? run_->digest : r.digest;
  if (e.config_digest() != digest) {
    if (assembler_.discard(e.frame()))
      discarded(e.frame(), e.step(),
                "rank " + std::to_string(rank) + "'s end of frame carries configuration digest " +
                    hex(e.config_digest()) + ", the run's is " + hex(digest));
    return;
  }
  std::string why;
  bool whole = false;
  auto done = assembler_.end_of_frame(static_cast<int>(rank), e.frame(), e.step(), e.messages(), e.dropped(),
                                      &why, &whole);
  if (!why.empty()) discarded(e.frame(), e.step(), why);
  if (whole) {
    // Delivered: the rank's part of the frame arrived whole. Reported in its next Ack.
    r.last_frame = r.frames_received == 0 ? e.frame() : std::max(r.last_frame, e.frame());
    ++r.frames_received;
    if (!r.dirty) {
      r.dirty = true;
      dirty_.push_back(rank);
    }
    if (!same(r.identity, identity))
      r.identity.assign(identity.data<char>(), identity.size());  // reconnected
  }
  log_abandoned();
  if (done) deliver(std::move(*done));
}

void Ingest::on_bye(const wire::Header& h, std::uint32_t rank, Rank& r) {
  if (!r.bye) ++byes_;
  r.bye = true;
  const auto& b = h.bye();
  spdlog::info("rank {} closed: {} frames produced, {} sent, {} dropped", rank, b.frames_produced(),
               b.frames_sent(), b.frames_dropped());
  // Before rank 0's Config its digest cannot be checked: the final count waits for it (rank 0's Config
  // precedes rank 0's Bye, so it comes before the run is over).
  if (!run_ && !config_broken_)
    r.bye_ack_due = true;
  else
    send_ack(rank, r, true);
}

void Ingest::deliver(CompleteFrame f) {
  if (config_broken_) return;
  if (!run_) {
    // Bounded like the assembler: rank 0's configuration may arrive after other ranks' first frames.
    if (waiting_.size() >= max_pending_) {
      spdlog::warn("frame {} given up: no configuration from rank 0 after {} complete frames",
                   waiting_.front().frame, waiting_.size());
      waiting_.erase(waiting_.begin());
      ++discarded_;
    }
    waiting_.push_back(std::move(f));
    return;
  }
  // Payloads that came before the configuration were not checked against it yet.
  if (const std::string bad = check_cellfields(*run_, f); !bad.empty())
    return discarded(f.frame, f.step, bad);
  deliver_(run_, std::move(f));
}

void Ingest::discarded(std::uint64_t frame, std::int64_t step, const std::string& why) {
  ++discarded_;
  spdlog::warn("frame {} (step {}) discarded: {}", frame, step, why);
}

void Ingest::log_abandoned() {
  for (auto f : assembler_.take_abandoned()) {
    ++discarded_;
    spdlog::warn("frame {} given up: incomplete while {} newer frames were pending", f, max_pending_);
  }
}

bool Ingest::run_over() const {
  return run_known_ && byes_ == ranks_;
}

void Ingest::send_due_acks(std::chrono::steady_clock::time_point now) {
  // Scanned at most every 25 ms: an Ack is at most that late, and a busy ingest does not pay per batch.
  if (dirty_.empty() || now < next_scan_) return;
  next_scan_ = now + std::chrono::milliseconds(25);
  std::size_t keep = 0;
  for (std::uint32_t n : dirty_) {
    Rank& r = rank_[n];
    if (!r.dirty) continue;  // acknowledged since (its Bye)
    if (now - r.last_ack >= kAckInterval)
      send_ack(n, r, false);
    else
      dirty_[keep++] = n;
  }
  dirty_.resize(keep);
}

void Ingest::send_ack(std::uint32_t rank, Rank& r, bool bye) {
  wire::Header h;
  h.set_version(wire::VERSION_CURRENT);
  h.set_run_id(run_id_);
  h.set_rank(rank);
  auto* a = h.mutable_ack();
  a->set_frames_received(r.frames_received);
  a->set_last_frame(r.last_frame);
  a->set_bye(bye);
  a->set_server(server_name_);
  const std::string bytes = h.SerializeAsString();
  r.dirty = false;
  r.last_ack = std::chrono::steady_clock::now();
  try {
    // Never blocks: a peer that is gone or does not read loses its Ack (ROUTER drops it), ingest goes on.
    zmq::message_t id(r.identity.data(), r.identity.size());
    if (!socket_.send(id, zmq::send_flags::sndmore | zmq::send_flags::dontwait)) return;
    socket_.send(zmq::buffer(bytes), zmq::send_flags::dontwait);
  } catch (const zmq::error_t& e) {
    spdlog::debug("ack to rank {} not sent: {}", rank, e.what());
  }
}

}  // namespace povstream::server
