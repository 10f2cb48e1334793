#include "povstream/server/movie.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <stdexcept>
#include <thread>

#include "povstream/server/process.hpp"

namespace povstream::server {
namespace fs = std::filesystem;

std::vector<std::pair<std::uint64_t, std::string>> movie_frames(const std::string& dir, int camera) {
  std::vector<std::pair<std::uint64_t, std::string>> frames;
  const std::regex re("Cam" + std::to_string(camera) + "_([0-9]{1,18})\\.png");
  const fs::path png = fs::path(dir) / "png";
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(png, ec)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (std::regex_match(name, m, re)) frames.emplace_back(std::stoull(m[1]), name);
  }
  std::sort(frames.begin(), frames.end());
  return frames;
}

std::string make_movie(const std::string& dir, const MovieOptions& o) {
  // Numeric frame order (Cam0_10 after Cam0_9), gaps allowed: the pictures are linked as 000000.png,
  // 000001.png, ... in a private directory and read as an image sequence at the movie's rate, which gives
  // one video frame per picture (the concat demuxer with durations gives one frame too many).
  const auto frames = movie_frames(dir, o.camera);
  const fs::path png = fs::path(dir) / "png";
  if (frames.empty())
    throw std::runtime_error("no " + (png / ("Cam" + std::to_string(o.camera) + "_<frame>.png")).string());

  const fs::path seq = png / (".movie-Cam" + std::to_string(o.camera) + "." + std::to_string(getpid()));
  fs::remove_all(seq);
  fs::create_directories(seq);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06zu.png", i);
    fs::create_symlink(fs::path("..") / frames[i].second, seq / name);
  }
  const fs::path out =
      o.out.empty() ? fs::path(dir) / ("Cam" + std::to_string(o.camera) + ".mp4") : fs::path(o.out);
  if (!out.parent_path().empty()) fs::create_directories(out.parent_path());
  const fs::path tmp = out.parent_path() / ("." + out.filename().string() + ".tmp.mp4");
  const std::string fps = std::to_string(o.fps);
  // Even dimensions for yuv420p; H.264 for players everywhere.
  const std::vector<std::string> argv{"ffmpeg",
                                      "-y",
                                      "-loglevel",
                                      "error",
                                      "-framerate",
                                      fps,
                                      "-i",
                                      "%06d.png",
                                      "-vf",
                                      "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                                      "-c:v",
                                      "libx264",
                                      "-pix_fmt",
                                      "yuv420p",
                                      "-r",
                                      fps,
                                      fs::absolute(tmp).string()};
  // ffmpeg's -progress writes `frame=N` blocks to a file while it encodes; read it for the caller's
  // progress display while ffmpeg runs on its own thread.
  ProcessResult r;
  if (!o.progress) {
    r = run_process(argv, seq.string(), std::chrono::minutes(10));
  } else {
    const fs::path progress = fs::absolute(seq / ".progress");
    std::vector<std::string> with = argv;
    with.insert(with.end() - 1, {"-nostats", "-progress", progress.string()});
    std::atomic<bool> finished{false};
    std::thread encoder([&] {
      r = run_process(with, seq.string(), std::chrono::minutes(10));
      finished = true;
    });
    std::size_t last = 0;
    o.progress(0, frames.size());
    while (!finished.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      std::ifstream in(progress);
      std::string line;
      std::size_t n = last;
      while (std::getline(in, line))
        if (line.rfind("frame=", 0) == 0) n = std::strtoull(line.c_str() + 6, nullptr, 10);
      if (n > last) o.progress(last = std::min(n, frames.size()), frames.size());
    }
    encoder.join();
    if (r.exit_code == 0 && last < frames.size()) o.progress(frames.size(), frames.size());
  }
  std::error_code ec;
  fs::remove_all(seq, ec);
  if (r.exit_code != 0) {
    fs::remove(tmp, ec);
    throw std::runtime_error("ffmpeg failed (exit " + std::to_string(r.exit_code) + "): " + r.output);
  }
  fs::rename(tmp, out);
  return out.string();
}

}  // namespace povstream::server
