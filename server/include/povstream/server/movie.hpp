#pragma once
// `povstream movie DIR`: the report's GenerateMPG.py — png/Cam<N>_<frame>.png in frame order to an MP4.
#include <string>

namespace povstream::server {

struct MovieOptions {
  int camera = 0;
  double fps = 10;
  std::string out;  // default DIR/Cam<N>.mp4
};

// Returns the movie's path; throws std::runtime_error with ffmpeg's last lines on failure.
std::string make_movie(const std::string& dir, const MovieOptions& o);

}  // namespace povstream::server
