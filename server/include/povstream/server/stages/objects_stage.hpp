#pragma once
// The Objects stage: a frame's rigid objects (PAYLOAD_KIND_OBJECTS records, one per object and rank) to
// the frame's include dat/Objects_<frame>.inc (scene/objects.hpp), and Globals.inc's objects section,
// which selects it by timestep.
//   write   (any writer thread) decodes and checks the records and keys them by id: of two records of one
//           id in a frame (two ranks reporting one object, e.g. a shadow copy), the lowest rank's is kept
//           and the others are counted.
//   commit  (the ordered step: frame order, one frame at a time) adds the frame to the history the stage
//           keeps: every object's last state, its track (vis types with `track`), the run's largest force
//           (of vis types with `force`), and writes the include from it. An object absent from a frame keeps
//           its declarations with its last state and is not drawn; when it returns, its track goes on from
//           where it was. The history starts at the first frame this server received (a server attached
//           during a run says so in the include and its log).
// With K server processes write() gathers every process's records to process 0, which keeps them as one
// process does (its commit() alone runs); the others keep nothing.
#include <atomic>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "povstream/scene/objects.hpp"
#include "povstream/server/stage.hpp"

namespace povstream::server::stages {

class ObjectsStage : public Stage {
 public:
  PayloadKind kind() const override { return PayloadKind::Objects; }
  std::string globals_section(const RunConfig& run) const override;
  std::vector<SceneFile> static_files(const RunConfig& run) const override;
  void write(const RunConfig& run, const CompleteFrame& frame, const std::string& out_dir,
             WrittenFrame& out) const override;
  void commit(const RunConfig& run, WrittenFrame& out) override;

  // Records of an id that another (lower) rank also reported in the same frame, over the run.
  std::uint64_t duplicates() const { return duplicates_.load(); }
  // Records refused (not float64 records of 22 values, not finite, unknown shape, ...), over the run.
  std::uint64_t rejected() const { return rejected_.load(); }

  // The length of the cone of the run's largest force: a quarter of the domain's longest side.
  static double force_length(const RunConfig& run);

  // Caps (docs/RELIABILITY.md): objects in a frame and known over a run, points of all tracks of a run,
  // and the magnitude of a record's sizes, positions, velocities and forces (lattice units).
  static constexpr std::size_t kMaxObjects = std::size_t(1) << 20;
  static constexpr std::size_t kMaxTrackPoints = std::size_t(1) << 24;
  static constexpr double kMaxMagnitude = 1e12;

 private:
  // write()'s work on the frame's payloads (every process's, on process 0 of K): keeps them by id.
  void keep(std::uint64_t frame, std::vector<const Payload*> payloads, WrittenFrame& w) const;

  struct Known {
    scene::ObjectState state;
    std::vector<config::Vec3> track;
    std::uint64_t track_from = 0;
    bool present = false;
  };
  std::uint64_t run_id_ = 0;
  bool started_ = false;
  std::uint64_t history_from_ = 0;
  double max_force_ = 0;
  std::map<std::uint64_t, Known> known_;
  std::size_t track_points_ = 0;  // of every track in known_
  mutable std::atomic<std::uint64_t> duplicates_{0}, rejected_{0};
};

}  // namespace povstream::server::stages
