#include "povstream/server/frame_writer.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "povstream/scene/scene_writer.hpp"
#include "povstream/server/cluster/comm.hpp"

namespace povstream::server {
namespace {

// A restarted server resuming a run finds its static scene in place: a file with the same bytes is left
// alone (renders of earlier frames may be reading it), a missing or different one is written.
void put_static(const std::string& dir, const std::string& path, const std::string& text) {
  std::ifstream in(dir + "/" + path, std::ios::binary);
  if (in) {
    std::ostringstream have;
    have << in.rdbuf();
    if (have.str() == text) return;
  }
  scene::write_text_atomic(dir, path, text);
}

}  // namespace

FrameWriter::FrameWriter(std::string out_dir, std::vector<std::unique_ptr<Stage>> stages)
    : out_(std::move(out_dir)), stages_(std::move(stages)) {}

WrittenFrame FrameWriter::write(const RunConfig& run, const CompleteFrame& frame) const {
  WrittenFrame w;
  w.frame = frame.frame;
  w.step = frame.step;
  // The frame's solver step, for the picture's stamp: a scene file, visible with the frame (process 0's
  // of a K-process job: the others' would be gathered to it as copies).
  if (frame.processes().rank() == 0)
    w.scene_files.push_back({scene::frame_inc_path(frame.frame), scene::frame_inc(frame.frame, frame.step)});
  try {
    for (const auto& stage : stages_) stage->write(run, frame, out_, w);
  } catch (...) {
    discard(w);  // the files the stages wrote before one failed
    throw;
  }
  return w;
}

void FrameWriter::discard(const WrittenFrame& w) const {
  namespace fs = std::filesystem;
  std::error_code ec;
  for (const auto& f : w.files) fs::remove(fs::path(out_) / f, ec);
  for (const auto& f : w.scene_files) fs::remove(fs::path(out_) / f.path, ec);
}

void FrameWriter::write_scene(const RunConfig& run) {
  const auto& cfg = run.povray;
  for (const auto& [index, content] : run.resources) put_static(out_, scene::resource_path(index), content);
  std::vector<std::string> sections;
  for (const auto& stage : stages_) {
    for (const auto& f : stage->static_files(run)) put_static(out_, f.path, f.text);
    sections.push_back(stage->globals_section(run));
  }
  for (const auto& cam : cfg.cameras)
    put_static(out_, scene::camera_path(cam.id), scene::camera_pov(cfg, cam));
  // Globals.inc last: once it names a file that is static over the run, that file exists.
  put_static(out_, scene::globals_inc_path(), scene::compose_globals_inc(cfg, sections));
  scene_written_ = true;
  scene_run_ = run.run_id;
}

void FrameWriter::commit(const RunConfig& run, WrittenFrame& w) {
  if (!scene_written_ || scene_run_ != run.run_id) write_scene(run);
  for (const auto& stage : stages_) stage->commit(run, w);
  for (const auto& f : w.scene_files) scene::write_text_atomic(out_, f.path, f.text);
}

WriteOutage::WriteOutage(std::string out_dir) : out_(std::move(out_dir)) {}

namespace {
double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

void WriteOutage::lost(std::uint64_t frame, const std::string& error) {
  ++total_;
  const auto now = Clock::now();
  if (lost_now_++ == 0) {
    ++outages_;
    first_ = frame;
    first_error_ = error;
    started_ = now;
    next_summary_ = 10;
  }
  last_ = frame;
  last_error_ = error;
  if (lost_now_ == 1) {
    logged_ = now;
    spdlog::error(
        "output {} is not writable: frame {} lost: {}. The stream goes on: ranks are still read and "
        "acknowledged, frames that cannot be written are dropped, and writing resumes by itself",
        out_, frame, error);
  } else if (lost_now_ <= kDetailed) {
    logged_ = now;
    spdlog::error("frame {} lost: {}{}", frame, error,
                  lost_now_ == kDetailed ? " (further losses of this outage are summarised)" : "");
  } else if (lost_now_ == next_summary_ || now - logged_ >= kSummaryEvery) {
    if (lost_now_ == next_summary_) next_summary_ *= 10;
    logged_ = now;
    spdlog::error(
        "output {} still not writable: {} frames lost since frame {} ({:.0f} s), last: frame {}: {}", out_,
        lost_now_, first_, seconds_since(started_), frame, error);
  }
}

void WriteOutage::written(std::uint64_t frame) {
  if (lost_now_ == 0) return;
  spdlog::warn("writing resumed at frame {} after {} frames lost (frames {}..{}, {:.0f} s; first error: {})",
               frame, lost_now_, first_, last_, seconds_since(started_), first_error_);
  lost_now_ = 0;
}

void WriteOutage::finish() {
  if (lost_now_ == 0) return;
  spdlog::error(
      "output {} was still not writable at the end: {} frames lost (frames {}..{}, {:.0f} s); last "
      "error: {}",
      out_, lost_now_, first_, last_, seconds_since(started_), last_error_);
  lost_now_ = 0;
}

}  // namespace povstream::server
