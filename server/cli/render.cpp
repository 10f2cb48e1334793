// `povstream render DIR`: renders the frames an output directory holds (the report's GeneratePOV.py).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <regex>
#include <thread>

#include "commands.hpp"
#include "povstream/server/manifest.hpp"
#include "povstream/server/preview.hpp"
#include "povstream/server/render_pool.hpp"
#include "preview_options.hpp"
#include "progress.hpp"
#include "render_options.hpp"
#include "signals.hpp"

namespace povstream::cli {
namespace fs = std::filesystem;

namespace {

std::vector<int> cameras_in(const std::string& dir) {
  std::vector<int> cams;
  const std::regex re("Cam([0-9]+)\\.pov");
  for (const auto& e : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (std::regex_match(name, m, re)) cams.push_back(std::stoi(m[1]));
  }
  std::sort(cams.begin(), cams.end());
  return cams;
}

std::pair<std::uint64_t, std::uint64_t> parse_frames(const std::string& text) {
  const std::regex re("([0-9]{1,18})\\.\\.([0-9]{1,18})|([0-9]{1,18})");
  std::smatch m;
  if (!std::regex_match(text, m, re))
    throw CLI::ValidationError("--frames", "expected A..B or N (frame numbers), got '" + text + "'");
  if (m[3].matched) return {std::stoull(m[3]), std::stoull(m[3])};
  const std::uint64_t a = std::stoull(m[1]), b = std::stoull(m[2]);
  if (a > b)
    throw CLI::ValidationError("--frames", text + " is reversed: the first frame comes after the last (" +
                                               std::string(m[2]) + ".." + std::string(m[1]) + "?)");
  return {a, b};
}

std::string list_cameras(const std::vector<int>& cams) {
  std::string s;
  for (int c : cams) s += (s.empty() ? "" : ", ") + ("Cam" + std::to_string(c) + ".pov");
  return s;
}

// "0..5" or "0..5 (4 frames)" when there are gaps.
std::string describe_frames(const std::vector<server::ManifestEntry>& entries) {
  std::uint64_t lo = entries.front().frame, hi = lo;
  for (const auto& e : entries) {
    lo = std::min(lo, e.frame);
    hi = std::max(hi, e.frame);
  }
  std::string s = std::to_string(lo) + ".." + std::to_string(hi);
  if (hi - lo + 1 != entries.size()) s += " (" + std::to_string(entries.size()) + " frames)";
  return s;
}

// A standing server's root holds other runs in directories of their own: name them.
std::string runs_under(const std::string& dir) {
  std::string s;
  std::size_t n = 0;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (it.depth() > 3) it.disable_recursion_pending();
    if (it->path().filename() != "manifest.tsv" || it->path().parent_path() == fs::path(dir)) continue;
    if (++n <= 5) s += (s.empty() ? "" : ", ") + it->path().parent_path().string();
  }
  if (n == 0) return "";
  return "; runs in directories of their own: " + s +
         (n > 5 ? " and " + std::to_string(n - 5) + " more" : "");
}

}  // namespace

Command add_render(CLI::App& app) {
  auto* sub = app.add_subcommand("render", "Render an output directory's frames with POV-Ray into png/");
  struct Opts {
    std::string dir, frames;
    int camera = -1;  // -1: all
    bool force = false;
    RenderQueueCli queue;
  };
  auto o = std::make_shared<Opts>();
  auto preview = std::make_shared<PreviewCli>();
  sub->add_option("DIR", o->dir, "output directory written by povstream serve")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub->add_option("--camera", o->camera, "only this camera (default: all Cam<N>.pov)")
      ->check(int_range(0, 1 << 20));
  sub->add_option("--frames", o->frames, "frames A..B or N (default: every frame in manifest.tsv)");
  add_render_queue_options(sub, o->queue, "--backend", "local");
  sub->add_flag("--force", o->force, "render again frames that already have a picture");
  add_preview_options(sub, *preview);
  sub->footer(
      "Pictures are written as png/.Cam<N>_<frame>.<pid>.tmp.png and renamed when complete; temporaries "
      "of killed renders are removed by the next run. Each render's POV-Ray output (all its attempts) is "
      "kept in log/render_<frame>_<cam>.log and every attempt is a line of log/jobs.tsv. --backend none "
      "lists the renders that would run. --backend slurm submits one sbatch job per picture (SLURM_CONF "
      "and the cluster's defaults apply) and follows it with squeue/scontrol. SIGINT/SIGTERM stops the "
      "povray processes (slurm: scancel), removes their temporaries and exits 130/143.");
  return {
      sub, [o, preview] {
        finish_render_queue_options(o->queue, "--backend");
        const auto& q = o->queue.queue;
        const auto cams = cameras_in(o->dir);
        if (cams.empty())
          throw UsageError("no Cam<N>.pov in " + o->dir + ": not a povstream output directory");
        if (o->camera >= 0 && std::find(cams.begin(), cams.end(), o->camera) == cams.end())
          throw UsageError("no camera " + std::to_string(o->camera) + " in " + o->dir + ": it has " +
                           list_cameras(cams));
        const auto entries = server::Manifest::read(o->dir);
        if (entries.empty())
          throw UsageError("no frames in " + o->dir + "/manifest.tsv: not a povstream output directory, " +
                           "or the server has not written a frame yet" + runs_under(o->dir));
        std::uint64_t first = 0, last = UINT64_MAX;
        if (!o->frames.empty()) std::tie(first, last) = parse_frames(o->frames);
        std::vector<server::RenderJob> jobs;
        std::size_t selected = 0;
        for (const auto& e : entries) {
          if (e.frame < first || e.frame > last) continue;
          for (int c : cams) {
            if (o->camera >= 0 && c != o->camera) continue;
            ++selected;
            if (!o->force && fs::exists(fs::path(o->dir) / server::png_path(c, e.frame))) continue;
            jobs.push_back({e.frame, c});
          }
        }
        if (selected == 0)
          throw UsageError("no frame " + (first == last ? std::to_string(first) : "in " + o->frames) +
                           " in " + o->dir + ": manifest.tsv lists frames " + describe_frames(entries));
        for (const auto& [cam, settings] : q.cameras)
          if (std::find(cams.begin(), cams.end(), cam) == cams.end())
            throw UsageError("--cam-settings names camera " + std::to_string(cam) + ", but " + o->dir +
                             " has " + list_cameras(cams));
        if (q.backend == server::RenderBackend::None) {
          std::sort(jobs.begin(), jobs.end(), [&](const server::RenderJob& a, const server::RenderJob& b) {
            if (a.frame != b.frame)
              return q.order == server::RenderOrder::NewestFirst ? a.frame > b.frame : a.frame < b.frame;
            return a.camera < b.camera;
          });
          for (const auto& j : jobs) std::printf("%s\n", server::png_path(j.camera, j.frame).c_str());
          std::fprintf(stderr, "--backend none: %zu render(s) not done\n", jobs.size());
          return kExitOk;
        }
        // --preview: every selected frame, in order, in a lane of its own ahead of the renders.
        std::unique_ptr<server::PreviewLane> lane;
        if (preview->finish()) {
          auto& po = preview->options;
          po.newest_only = false;
          if (po.camera < 0) po.camera = o->camera >= 0 ? o->camera : cams.front();
          if (std::find(cams.begin(), cams.end(), po.camera) == cams.end())
            throw UsageError("no camera " + std::to_string(po.camera) + " in " + o->dir +
                             " for --preview-camera: it has " + list_cameras(cams));
          try {
            lane = std::make_unique<server::PreviewLane>(o->dir, po);
          } catch (const std::invalid_argument& e) {
            throw UsageError(e.what());
          }
          for (const auto& e : entries) {
            if (e.frame < first || e.frame > last) continue;
            lane->offer({e.frame, e.step, po.camera,
                         server::written_time(o->dir, e).value_or(std::chrono::system_clock::now())});
          }
        }
        const auto& stop = stop_on_signals("stopping the renders (Ctrl-C again to quit at once)");
        Progress progress(jobs.size(), "rendered");
        server::RenderPool pool(o->dir, q);
        if (pool.stale_removed())
          std::fprintf(stderr, "removed %zu temporary picture(s) of killed renders from %s/png\n",
                       pool.stale_removed(), o->dir.c_str());
        if (jobs.empty()) {
          std::fprintf(stderr,
                       "nothing to render in %s: all %zu picture(s) exist (--force renders them again)\n",
                       o->dir.c_str(), selected);
          if (!lane) return kExitOk;
        }
        pool.on_done([&](const server::RenderJob& j, const std::string& err) {
          progress.done(server::png_path(j.camera, j.frame), err);
        });
        pool.on_retry([&](const server::RenderJob& j, const std::string& err) {
          std::fprintf(stderr, "%s: attempt %d of %d failed, queued again: %s\n",
                       server::png_path(j.camera, j.frame).c_str(), j.attempt, q.retries + 1, err.c_str());
        });
        for (const auto& j : jobs) pool.submit(j);
        if (!jobs.empty() && !pool.drain_unless(stop)) {
          if (lane) lane->cancel();
          const auto left = pool.cancel();
          std::fprintf(stderr, "stopped: %llu rendered, %llu failed, %llu not rendered\n",
                       static_cast<unsigned long long>(pool.rendered()),
                       static_cast<unsigned long long>(pool.failed()), static_cast<unsigned long long>(left));
          return 128 + stop_signal();
        }
        if (lane) {
          while (!lane->idle())  // the signal handler cannot notify: look at the flag every 100 ms
            if (stop.load()) {
              lane->cancel();
              std::fprintf(stderr, "stopped: the previews not done are not rendered\n");
              return 128 + stop_signal();
            } else {
              std::this_thread::sleep_for(std::chrono::milliseconds(100));
            }
          lane->close();
          std::fprintf(stderr, "previews in %s: %llu rendered, %llu failed\n", lane->dir().c_str(),
                       static_cast<unsigned long long>(lane->rendered()),
                       static_cast<unsigned long long>(lane->failed()));
        }
        return pool.failed() || (lane && lane->failed()) ? kExitFailed : kExitOk;
      }};
}

}  // namespace povstream::cli
