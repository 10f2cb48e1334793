#pragma once
// `povstream movie DIR`: the report's GenerateMPG.py — png/Cam<N>_<frame>.png in frame order to an MP4
// with exactly one video frame per picture.
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace povstream::server {

struct MovieOptions {
  int camera = 0;
  double fps = 10;
  std::string out;  // default DIR/Cam<N>.mp4; missing directories are created
  // Called while ffmpeg encodes (from the calling thread): video frames encoded so far, of `total`.
  std::function<void(std::size_t encoded, std::size_t total)> progress;
};

// The camera's pictures in DIR/png in numeric frame order: (frame, file name).
std::vector<std::pair<std::uint64_t, std::string>> movie_frames(const std::string& dir, int camera);

// Returns the movie's path; throws std::runtime_error with ffmpeg's last lines on failure (and when there
// is no picture).
std::string make_movie(const std::string& dir, const MovieOptions& o);

}  // namespace povstream::server
