#include <spdlog/spdlog.h>

#include <csignal>

#include "commands.hpp"
#include "povstream/server/server.hpp"

namespace povstream::cli {
namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}
}  // namespace

Command add_serve(CLI::App& app) {
  auto* sub =
      app.add_subcommand("serve", "Gather frames from a running solver's ranks, write the scene, render it");
  auto o = std::make_shared<server::ServeOptions>();
  auto size = std::make_shared<std::string>("640x480");
  auto verbose = std::make_shared<bool>(false);
  sub->add_option("--listen", o->listen, "ZeroMQ endpoint to bind (loopback by default)")
      ->capture_default_str();
  sub->add_option("--out", o->out, "output directory (Globals.inc, Cam<N>.pov, dat/, res/, png/)")
      ->required();
  sub->add_option("--render", o->render,
                  "render completed frames: none or local (a pool of povray processes)")
      ->check(CLI::IsMember({"none", "local"}))
      ->capture_default_str();
  sub->add_option("--workers", o->workers, "povray processes for --render local")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--writers", o->writers,
                  "writer threads: frames are written in parallel and committed in frame order")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  sub->add_option("--size", *size, "image size WIDTHxHEIGHT")->capture_default_str();
  sub->add_option("--antialias", o->render_settings.antialias, "POV-Ray antialiasing threshold (0: off)");
  sub->add_flag("--exit-after-run", o->exit_after_run,
                "exit when every rank of the run has closed and all is written");
  sub->add_option("--max-pending", o->max_pending,
                  "frames gathered at once before old incomplete ones are given up")
      ->capture_default_str();
  sub->add_flag("-v,--verbose", *verbose, "debug messages");
  return {sub, [o, size, verbose] {
            auto [w, h] = parse_size(*size);
            o->render_settings.width = w;
            o->render_settings.height = h;
            if (*verbose) spdlog::set_level(spdlog::level::debug);
            std::signal(SIGINT, on_signal);
            std::signal(SIGTERM, on_signal);
            server::Server s(*o);
            return s.run(g_stop);
          }};
}

}  // namespace povstream::cli
