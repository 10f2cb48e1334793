#pragma once
// The render queue's options, the same for `povstream serve --render …` and `povstream render --backend …`.
#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include "povstream/server/render_pool.hpp"

namespace povstream::cli {

struct RenderQueueCli {
  server::RenderQueueOptions queue;
  std::string backend = "local";
  std::string size = "640x480", photons = "on", legend = "on", stamp = "on", order = "in-order";
  std::vector<std::string> cam_settings;
  double timeout_s = 600, poll_s = 1;
};

// Adds the backend option (`backend_option`: "--render" or "--backend"), --workers, the settings and the
// queue's order, retries and Slurm options to `sub`; the values land in `c`.
void add_render_queue_options(CLI::App* sub, RenderQueueCli& c, const std::string& backend_option,
                              const std::string& default_backend);
// Parses what add_render_queue_options could not check alone (size, per-camera settings) into c.queue.
// Throws CLI::ValidationError naming the option.
void finish_render_queue_options(RenderQueueCli& c, const std::string& backend_option);

}  // namespace povstream::cli
