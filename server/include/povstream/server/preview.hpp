#pragma once
// `--preview DIR`: a fast look at every committed frame, beside the full-quality renders.
//   lane     one povray process of its own (the render queue never delays it, it never delays the queue),
//            small, without antialiasing and without photons;
//   skipping when frames are committed faster than previews render, the frames waiting are replaced by
//            the newest one (counted as skipped), so the preview shows the run as it is now;
//   files    DIR/latest.png (replaced by rename: a reader only ever sees a complete picture), the last
//            `strip` previews as DIR/strip/Cam<N>_<frame>.png, DIR/latest.json and DIR/index.html (static,
//            reloads itself, works from a file:// URL, steps back through the strip with the frame chosen in
//            its URL fragment, #frame=N). Each file is written whole and renamed into place.
// A preview renders as the render queue's local backend does (render_backend.hpp): the same povray command
// line with the preview's settings (povstream_photons declared alike), the same checks of the picture,
// the same error lines. POV-Ray only reads and writes files under its working directory (and /tmp,
// $HOME): it renders into a temporary picture in the output directory, which the lane then copies into DIR.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "povstream/server/render_pool.hpp"

namespace povstream::server {

// A render's settings with the preview's defaults: fast by its size, no antialiasing and no photons.
struct PreviewSettings : RenderSettings {
  PreviewSettings() {
    width = 160;
    height = 120;
    // POV-Ray's +Q. Below 9 POV-Ray draws no media, and media draw the DensFields: 9 is the lowest quality
    // that shows the fields.
    quality = 9;
    antialias = 0;
    photons = false;  // and photons off whatever the scene's global_settings say (the wrapper scene)
    threads = 1;      // POV-Ray +WT: a small picture; the cores stay with the full-quality renders
    timeout = std::chrono::minutes(5);
  }
};

struct PreviewOptions {
  std::string dir;          // the preview directory; empty: no preview
  int camera = -1;          // -1: the run's lowest camera number
  std::size_t strip = 12;   // previews kept in DIR/strip (the latest included)
  int refresh_s = 2;        // index.html reloads itself this often
  bool newest_only = true;  // false: every offered frame, in order (`povstream render DIR --preview`)
  PreviewSettings settings;
};

inline constexpr std::size_t kMaxPreviewStrip = 1000;

struct PreviewFrame {
  std::uint64_t frame = 0;
  std::int64_t step = 0;
  int camera = 0;
  std::chrono::system_clock::time_point written;  // when the frame was committed (its files written)
};

// The frames waiting for the lane. With newest_only a new frame replaces the one waiting (skipped).
class PreviewQueue {
 public:
  explicit PreviewQueue(bool newest_only) : newest_only_(newest_only) {}
  void push(const PreviewFrame& f);
  // The next frame to render and how many frames it replaced since the last pop.
  std::optional<PreviewFrame> pop(std::uint64_t* skipped_before = nullptr);
  void clear() { waiting_.clear(); }  // not counted as skipped
  bool empty() const { return waiting_.empty(); }
  std::size_t size() const { return waiting_.size(); }
  std::uint64_t skipped() const { return skipped_; }

 private:
  bool newest_only_;
  std::deque<PreviewFrame> waiting_;
  std::uint64_t skipped_ = 0, skipped_since_pop_ = 0;
};

// What the page and latest.json show.
struct PreviewState {
  std::optional<PreviewFrame> latest;
  std::deque<PreviewFrame> strip;  // newest first, the latest included
  std::uint64_t rendered = 0, skipped = 0, failed = 0;
  std::string last_error;  // of the last failed preview, "" once one succeeds again
  PreviewSettings settings;
  int refresh_s = 2;
};

std::string strip_file(const PreviewFrame& f);  // relative to DIR: strip/Cam<N>_<frame>.png
std::string preview_page(const PreviewState& s);  // index.html: plain HTML and an inline script
std::string preview_json(const PreviewState& s);

// What the preview of frame f runs in the output directory: the render queue's povray command line for
// the frame with the preview's settings, rendering the wrapper scene `scene` into the temporary `picture`.
struct PreviewRun {
  std::string scene;    // .preview-Cam<N>.pov
  std::string picture;  // .preview-Cam<N>_<frame>.<pid>.tmp.png
  std::vector<std::string> argv;
};
PreviewRun preview_run(const PreviewFrame& f, const PreviewSettings& s);

// Renders frame f of camera f.camera in out_dir into `png` (the picture's bytes). Returns "" on success,
// else the reason with POV-Ray's error lines. `cancel` stops POV-Ray.
std::string render_preview(const std::string& out_dir, const PreviewFrame& f, const PreviewSettings& s,
                           std::string& png, const std::atomic<bool>* cancel = nullptr);

class PreviewLane {
 public:
  // Creates DIR (and DIR/strip, emptied of an earlier run's previews) and writes a first index.html.
  // Throws std::runtime_error if DIR cannot be made, or std::invalid_argument if it is the output
  // directory or its png/ (whose pictures the strip would overwrite).
  PreviewLane(std::string out_dir, PreviewOptions o);
  ~PreviewLane();  // close()
  PreviewLane(const PreviewLane&) = delete;
  PreviewLane& operator=(const PreviewLane&) = delete;

  void offer(const PreviewFrame& f);  // never waits for a render
  void close();                       // renders what is waiting, then stops. Idempotent.
  void cancel();                      // drops what is waiting, stops POV-Ray (within kTermGrace), stops

  bool idle() const;  // nothing waiting, nothing rendering
  std::uint64_t rendered() const;
  std::uint64_t skipped() const;
  std::uint64_t failed() const;
  const std::string& dir() const { return o_.dir; }

 private:
  void work();
  void publish(const PreviewFrame& f, const std::string& png);  // lane thread only
  void write_page();                                            // under mutex_
  void final_page();

  std::string out_;
  PreviewOptions o_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  PreviewQueue queue_;
  PreviewState state_;
  bool closing_ = false, busy_ = false;
  std::atomic<bool> cancel_{false};
  std::thread thread_;
};

}  // namespace povstream::server
