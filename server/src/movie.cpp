#include "povstream/server/movie.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <stdexcept>

#include "povstream/server/process.hpp"

namespace povstream::server {
namespace fs = std::filesystem;

std::string make_movie(const std::string& dir, const MovieOptions& o) {
  // Numeric frame order (Cam0_10 after Cam0_9), gaps allowed: ffmpeg's concat list, not a %d pattern.
  std::vector<std::pair<long long, std::string>> frames;
  const std::regex re("Cam" + std::to_string(o.camera) + "_([0-9]+)\\.png");
  const fs::path png = fs::path(dir) / "png";
  if (fs::is_directory(png))
    for (const auto& e : fs::directory_iterator(png)) {
      std::smatch m;
      const std::string name = e.path().filename().string();
      if (std::regex_match(name, m, re)) frames.emplace_back(std::stoll(m[1]), name);
    }
  if (frames.empty())
    throw std::runtime_error("no " + (png / ("Cam" + std::to_string(o.camera) + "_<frame>.png")).string());
  std::sort(frames.begin(), frames.end());

  const fs::path list = png / (".movie-Cam" + std::to_string(o.camera) + ".txt");
  {
    std::ofstream l(list);
    for (const auto& f : frames) l << "file '" << f.second << "'\nduration " << 1.0 / o.fps << "\n";
    l << "file '" << frames.back().second << "'\n";  // the concat demuxer drops the last duration otherwise
  }
  const fs::path out =
      o.out.empty() ? fs::path(dir) / ("Cam" + std::to_string(o.camera) + ".mp4") : fs::path(o.out);
  const fs::path tmp = out.parent_path() / ("." + out.filename().string() + ".tmp.mp4");
  // Even dimensions for yuv420p; H.264 for players everywhere.
  const std::vector<std::string> argv{"ffmpeg",
                                      "-y",
                                      "-loglevel",
                                      "error",
                                      "-f",
                                      "concat",
                                      "-safe",
                                      "0",
                                      "-i",
                                      fs::absolute(list).string(),
                                      "-vf",
                                      "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                                      "-c:v",
                                      "libx264",
                                      "-pix_fmt",
                                      "yuv420p",
                                      "-r",
                                      std::to_string(o.fps),
                                      fs::absolute(tmp).string()};
  const ProcessResult r = run_process(argv, png.string(), std::chrono::minutes(10));
  fs::remove(list);
  if (r.exit_code != 0) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw std::runtime_error("ffmpeg failed (exit " + std::to_string(r.exit_code) + "): " + r.output);
  }
  fs::rename(tmp, out);
  return out.string();
}

}  // namespace povstream::server
