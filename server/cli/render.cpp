// `povstream render DIR`: renders the frames an output directory holds (the report's GeneratePOV.py).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <regex>

#include "commands.hpp"
#include "povstream/server/manifest.hpp"
#include "povstream/server/render_pool.hpp"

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

std::pair<long long, long long> parse_frames(const std::string& text) {
  const std::regex re("([0-9]+)\\.\\.([0-9]+)|([0-9]+)");
  std::smatch m;
  if (!std::regex_match(text, m, re))
    throw CLI::ValidationError("--frames", "expected A..B or N, got '" + text + "'");
  if (m[3].matched) return {std::stoll(m[3]), std::stoll(m[3])};
  return {std::stoll(m[1]), std::stoll(m[2])};
}

// One line, rewritten in place on a terminal; plain log lines otherwise.
class Progress {
 public:
  explicit Progress(std::size_t total) : total_(total), tty_(isatty(STDERR_FILENO)), start_(clock::now()) {}
  void done(const std::string& what, const std::string& error) {
    std::lock_guard<std::mutex> lock(m_);
    ++n_;
    const double s = std::chrono::duration<double>(clock::now() - start_).count();
    const double eta = n_ ? s / n_ * (total_ - n_) : 0;
    if (!error.empty())
      std::fprintf(stderr, "%serror: %s: %s\n", tty_ ? "\r\033[K" : "", what.c_str(), error.c_str());
    if (tty_) {
      const int width = 30, filled = static_cast<int>(width * n_ / std::max<std::size_t>(total_, 1));
      std::fprintf(stderr, "\r\033[K[%s%s] %zu/%zu  %.0f s elapsed, ETA %.0f s",
                   std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), n_, total_, s,
                   eta);
      if (n_ == total_) std::fprintf(stderr, "\n");
    } else if (error.empty()) {
      std::fprintf(stderr, "rendered %s (%zu/%zu, ETA %.0f s)\n", what.c_str(), n_, total_, eta);
    }
  }

 private:
  using clock = std::chrono::steady_clock;
  std::mutex m_;
  std::size_t total_, n_ = 0;
  bool tty_;
  clock::time_point start_;
};

}  // namespace

Command add_render(CLI::App& app) {
  auto* sub = app.add_subcommand("render", "Render an output directory's frames with POV-Ray into png/");
  struct Opts {
    std::string dir, frames, size = "640x480";
    int camera = -1, workers = 1;
    double antialias = 0;
    bool force = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("DIR", o->dir, "output directory written by povstream serve")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub->add_option("--camera", o->camera, "only this camera (default: all Cam<N>.pov)");
  sub->add_option("--frames", o->frames, "frames A..B or N (default: every frame in manifest.tsv)");
  sub->add_option("--workers", o->workers, "povray processes at once")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--size", o->size, "image size WIDTHxHEIGHT")->capture_default_str();
  sub->add_option("--antialias", o->antialias, "POV-Ray antialiasing threshold (0: off)");
  sub->add_flag("--force", o->force, "render again frames that already have a picture");
  return {sub, [o] {
            server::RenderSettings s;
            std::tie(s.width, s.height) = parse_size(o->size);
            s.antialias = o->antialias;
            long long first = 0, last = -1;
            if (!o->frames.empty()) std::tie(first, last) = parse_frames(o->frames);
            std::vector<server::RenderJob> jobs;
            const auto cams = cameras_in(o->dir);
            if (cams.empty()) throw std::runtime_error("no Cam<N>.pov in " + o->dir);
            for (const auto& e : server::Manifest::read(o->dir)) {
              if (last >= first &&
                  (static_cast<long long>(e.frame) < first || static_cast<long long>(e.frame) > last))
                continue;
              for (int c : cams) {
                if (o->camera >= 0 && c != o->camera) continue;
                if (!o->force && fs::exists(fs::path(o->dir) / server::png_path(c, e.frame))) continue;
                jobs.push_back({e.frame, c});
              }
            }
            if (jobs.empty()) {
              std::fprintf(stderr,
                           "nothing to render in %s (all pictures exist, or no frames: see manifest.tsv)\n",
                           o->dir.c_str());
              return 0;
            }
            Progress progress(jobs.size());
            server::RenderPool pool(o->dir, o->workers, s);
            pool.on_done([&](const server::RenderJob& j, const std::string& err) {
              progress.done(server::png_path(j.camera, j.frame), err);
            });
            for (const auto& j : jobs) pool.submit(j);
            pool.drain();
            return pool.failed() ? 1 : 0;
          }};
}

}  // namespace povstream::cli
