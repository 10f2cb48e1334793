#include "povstream/server/movie.hpp"

#include <cstdio>

#include "commands.hpp"

namespace povstream::cli {

Command add_movie(CLI::App& app) {
  auto* sub = app.add_subcommand("movie", "Turn png/Cam<N>_<frame>.png into an MP4 with ffmpeg");
  struct Opts {
    std::string dir;
    server::MovieOptions m;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("DIR", o->dir, "output directory")->required()->check(CLI::ExistingDirectory);
  sub->add_option("--camera", o->m.camera, "camera number")->capture_default_str();
  sub->add_option("--fps", o->m.fps, "frames per second")->check(CLI::PositiveNumber)->capture_default_str();
  sub->add_option("--out", o->m.out, "movie file (default DIR/Cam<N>.mp4)");
  return {sub, [o] {
            std::printf("%s\n", server::make_movie(o->dir, o->m).c_str());
            return 0;
          }};
}

}  // namespace povstream::cli
