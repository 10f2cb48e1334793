#include "povstream/server/stages/objects_stage.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "../cluster/payload_exchange.hpp"
#include "povstream/server/cluster/comm.hpp"
#include "povstream/wire/object_record.hpp"

namespace povstream::server::stages {
namespace {

namespace rec = wire::object_record;

// One frame's objects after write(): by id, each the lowest rank's record.
struct FrameObjects {
  std::map<std::uint64_t, std::pair<int, scene::ObjectState>> by_id;  // id -> (rank, state)
  std::vector<std::string> notes;                                     // for the include's head
};

constexpr std::size_t kMaxNamed = 8;  // records named per frame in problems and notes; the rest counted

std::string from(const Payload& p) {
  return "rank " + std::to_string(p.rank) + "'s objects (patch " + std::to_string(p.patch) + ")";
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// The record's object, or why not. The adaptor checks the same rules on the rank (object_record.hpp); a
// record from another client is checked again here, since the scene text must never hold a NaN.
std::string decode(const double* r, scene::ObjectState& s) {
  const rec::Fields f = rec::of_record(r);
  double n;
  if (!rec::ok(f, rec::Source::Record, &n)) return rec::why(f, rec::Source::Record);
  // The scene's own bound, beyond the record's rules: sizes, positions, velocities and forces beyond this
  // are absurd for any lattice, and their squares (a force's magnitude, a track's steps) would overflow to
  // infinity, which POV-Ray cannot read.
  for (std::size_t i = rec::kSize; i < rec::kDoubles; ++i)
    if (!(std::fabs(r[i]) <= ObjectsStage::kMaxMagnitude))
      return rec::slot_name(i) + " is " + number(r[i]) + " (absurd: beyond " +
             number(ObjectsStage::kMaxMagnitude) + ")";
  s.id = rec::get_id(r);
  s.shape = static_cast<int>(r[rec::kShape]);
  s.vis_type = static_cast<int>(r[rec::kVisType]);
  const auto vec = [&](std::size_t at) { return config::Vec3{r[at], r[at + 1], r[at + 2]}; };
  s.size = vec(rec::kSize);
  s.position = vec(rec::kPosition);
  s.velocity = vec(rec::kVelocity);
  s.angular_velocity = vec(rec::kAngularVelocity);
  s.force = vec(rec::kForce);
  for (int i = 0; i < 4; ++i) s.rotation[i] = r[rec::kRotation + i] / n;
  return "";
}

double magnitude(const config::Vec3& v) {
  return std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
}

bool has(const RunConfig& run, int vis_type, bool config::VisType::*flag) {
  const auto it = run.povray.vistypes.find(vis_type);
  return it != run.povray.vistypes.end() && it->second.*flag;
}

// True when n is 1 or a power of two: logged then, so repeated events do not flood the log.
bool worth_logging(std::uint64_t before, std::uint64_t after) {
  for (std::uint64_t p = 1; p <= after && p != 0; p <<= 1)
    if (p > before) return true;
  return false;
}

}  // namespace

double ObjectsStage::force_length(const RunConfig& run) {
  const auto& c = run.domain.cells;
  return 0.25 * std::max({c[0], c[1], c[2], 1});
}

std::string ObjectsStage::globals_section(const RunConfig& run) const {
  return scene::objects_section(run.povray);
}

std::vector<SceneFile> ObjectsStage::static_files(const RunConfig&) const {
  return {};
}

void ObjectsStage::write(const RunConfig&, const CompleteFrame& frame, const std::string&,
                         WrittenFrame& w) const {
  std::vector<const Payload*> payloads;
  for (const auto& p : frame.of(PayloadKind::Objects)) payloads.push_back(&p);
  cluster::Comm& comm = frame.processes();
  if (comm.size() == 1) return keep(frame.frame, std::move(payloads), w);
  // K processes: the records are small, so process 0 takes every process's and keeps them as one process
  // does (its commit() alone writes the include); the others write nothing.
  const std::vector<Payload> all = cluster::gather_payloads(comm, payloads, 0);
  if (comm.rank() != 0) return;
  payloads.clear();
  for (const Payload& p : all) payloads.push_back(&p);
  keep(frame.frame, std::move(payloads), w);
}

void ObjectsStage::keep(std::uint64_t frame, std::vector<const Payload*> payloads, WrittenFrame& w) const {
  auto out = std::make_shared<FrameObjects>();
  // Lowest rank first (then patch): the first record of an id is the one kept, whatever the arrival order.
  std::stable_sort(payloads.begin(), payloads.end(), [](const Payload* a, const Payload* b) {
    return a->rank != b->rank ? a->rank < b->rank : a->patch < b->patch;
  });
  std::uint64_t refused = 0, duplicate = 0, over_cap = 0;
  std::map<std::uint64_t, std::vector<int>> duplicate_ranks;
  for (const Payload* p : payloads) {
    if (p->gridded || p->type != ValueType::Float64 || p->components != int(rec::kDoubles)) {
      w.problems.push_back(from(*p) + " as " + std::to_string(p->components) + " x " +
                           value_type_name(p->type) + (p->gridded ? " over a cell box" : " records") +
                           ": objects are records of " + std::to_string(rec::kDoubles) +
                           " float64 values (povstream.proto)");
      refused += p->records;
      continue;
    }
    // The bulk is a ZeroMQ message: copy each record out, its alignment is not guaranteed.
    const auto* bytes = static_cast<const unsigned char*>(p->data());
    double r[rec::kDoubles];
    for (std::uint64_t k = 0; k < p->records; ++k) {
      std::memcpy(r, bytes + k * sizeof r, sizeof r);
      scene::ObjectState s;
      const std::string why = decode(r, s);
      if (!why.empty()) {
        if (++refused <= kMaxNamed)
          w.problems.push_back(from(*p) + " record " + std::to_string(k) + ": " + why);
        continue;
      }
      if (out->by_id.size() >= kMaxObjects && !out->by_id.count(s.id)) {
        ++over_cap;
        continue;
      }
      const auto [it, fresh] = out->by_id.emplace(s.id, std::make_pair(p->rank, s));
      if (!fresh) {
        ++duplicate;
        auto& ranks = duplicate_ranks[s.id];
        if (ranks.empty()) ranks.push_back(it->second.first);
        ranks.push_back(p->rank);
      }
    }
  }
  if (refused > kMaxNamed)
    w.problems.push_back(std::to_string(refused - kMaxNamed) + " more object records refused");
  if (over_cap)
    w.problems.push_back(std::to_string(over_cap) + " object records beyond the " +
                         std::to_string(kMaxObjects) + " objects a frame may have: refused");
  refused += over_cap;
  if (refused) {
    const std::uint64_t before = rejected_.load();
    if (worth_logging(before, before + refused))
      spdlog::warn("frame {}: {} object record(s) refused ({} so far)", frame, refused,
                   before + refused);
  }
  if (duplicate) {
    std::string ids;
    std::size_t named = 0;
    for (const auto& [id, ranks] : duplicate_ranks) {
      if (named++ == kMaxNamed) {
        ids += ", ...";
        break;
      }
      ids += (ids.empty() ? "" : ", ") + std::to_string(id) + " (ranks";
      for (int r : ranks) ids += " " + std::to_string(r);
      ids += ")";
    }
    out->notes.push_back(std::to_string(duplicate) + " duplicate record(s) of " +
                         std::to_string(duplicate_ranks.size()) +
                         " id(s) in this frame, the lowest rank's kept: " + ids);
    const std::uint64_t before = duplicates_.fetch_add(duplicate);
    if (worth_logging(before, before + duplicate))
      spdlog::info("frame {}: {} (objects reported by two ranks; {} so far in this run)", frame,
                   out->notes.back(), before + duplicate);
  }
  rejected_ += refused;
  w.ordered[PayloadKind::Objects] = std::shared_ptr<const FrameObjects>(std::move(out));
}

void ObjectsStage::commit(const RunConfig& run, WrittenFrame& w) {
  if (!started_ || run_id_ != run.run_id) {
    // A new run: its history starts with its first frame that reaches this server.
    started_ = true;
    run_id_ = run.run_id;
    history_from_ = w.frame;
    max_force_ = 0;
    known_.clear();
    track_points_ = 0;
    if (w.frame > 0)
      spdlog::info(
          "objects: the first frame this server received is frame {}: tracks start there (the frames "
          "before it were not received)",
          w.frame);
  }
  const auto it = w.ordered.find(PayloadKind::Objects);
  const auto* held =
      it == w.ordered.end() ? nullptr : std::any_cast<std::shared_ptr<const FrameObjects>>(&it->second);
  const FrameObjects* fo = held ? held->get() : nullptr;
  for (auto& [id, k] : known_) k.present = false;
  std::uint64_t not_kept = 0;
  bool tracks_full = false;
  if (fo)
    for (const auto& [id, entry] : fo->by_id) {
      const scene::ObjectState& s = entry.second;
      // The history is capped (objects known over the run, points of every track): a peer sending new ids
      // every frame cannot grow it without bound.
      auto found = known_.find(id);
      if (found == known_.end()) {
        if (known_.size() >= kMaxObjects) {
          ++not_kept;
          continue;
        }
        found = known_.emplace(id, Known{}).first;
      }
      Known& k = found->second;
      if (k.track.empty()) k.track_from = w.frame;
      k.state = s;
      k.present = true;
      if (has(run, s.vis_type, &config::VisType::track)) {
        if (track_points_ < kMaxTrackPoints) {
          k.track.push_back(s.position);
          ++track_points_;
        } else {
          tracks_full = true;
        }
      }
      if (has(run, s.vis_type, &config::VisType::force))
        max_force_ = std::max(max_force_, magnitude(s.force));
    }
  if (not_kept)
    w.problems.push_back(std::to_string(not_kept) + " new object(s) not drawn: the run already knows " +
                         std::to_string(kMaxObjects) + " objects, the most the server keeps");
  if (tracks_full)
    w.problems.push_back("tracks stop growing: the run's tracks hold " + std::to_string(kMaxTrackPoints) +
                         " points, the most the server keeps");
  if (known_.empty()) return;  // no object so far in this run: no include (Globals.inc checks for it)

  scene::ObjectsFrame f;
  f.frame = w.frame;
  f.step = w.step;
  f.history_from = history_from_;
  f.max_force = max_force_;
  f.force_length = force_length(run);
  if (fo) f.notes = fo->notes;
  f.objects.reserve(known_.size());
  for (const auto& [id, k] : known_) {
    scene::FrameObject o;
    o.state = k.state;
    o.present = k.present;
    o.track = k.track.data();
    o.track_points = k.track.size();
    o.track_from = k.track_from;
    f.objects.push_back(o);
  }
  w.scene_files.push_back({scene::objects_frame_inc_path(w.frame), scene::objects_frame_inc(run.povray, f)});
  w.ordered.erase(PayloadKind::Objects);
}

}  // namespace povstream::server::stages
