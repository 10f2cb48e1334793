#include "povstream/server/movie.hpp"

#include <cstdio>

#include "commands.hpp"
#include "progress.hpp"

namespace povstream::cli {

Command add_movie(CLI::App& app) {
  auto* sub = app.add_subcommand("movie", "Turn png/Cam<N>_<frame>.png into an MP4 with ffmpeg");
  struct Opts {
    std::string dir;
    server::MovieOptions m;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("DIR", o->dir, "output directory")->required()->check(CLI::ExistingDirectory);
  sub->add_option("--camera", o->m.camera, "camera number")
      ->check(int_range(0, 1 << 20))
      ->capture_default_str();
  sub->add_option("--fps", o->m.fps, "frames per second (at most 1000)")
      ->check(positive_up_to(1000))
      ->capture_default_str();
  sub->add_option("--out", o->m.out, "movie file (default DIR/Cam<N>.mp4; missing directories are created)")
      ->check(not_empty("name the movie file"));
  return {sub, [o] {
            if (server::movie_frames(o->dir, o->m.camera).empty())
              throw UsageError("no png/Cam" + std::to_string(o->m.camera) + "_<frame>.png in " + o->dir +
                               " (povstream render " + o->dir + " makes them)");
            Progress progress(server::movie_frames(o->dir, o->m.camera).size(), "encoded");
            server::MovieOptions m = o->m;
            m.progress = [&](std::size_t n, std::size_t) { progress.at(n, "video frames"); };
            std::string movie;
            try {
              movie = server::make_movie(o->dir, m);
            } catch (...) {
              progress.finish();  // the error on a line of its own
              throw;
            }
            progress.finish();
            std::printf("%s\n", movie.c_str());
            return kExitOk;
          }};
}

}  // namespace povstream::cli
