#include "render_options.hpp"

#include "commands.hpp"

namespace povstream::cli {

void add_render_queue_options(CLI::App* sub, RenderQueueCli& c, const std::string& backend_option,
                              const std::string& default_backend) {
  c.backend = default_backend;
  auto& q = c.queue;
  sub->add_option(backend_option, c.backend,
                  "render with: none, local (a pool of povray processes) or slurm (one sbatch job per "
                  "picture; the cluster's nodes must see the output directory)")
      ->check(CLI::IsMember({"none", "local", "slurm"}))
      ->capture_default_str();
  sub->add_option("--workers", q.workers,
                  "local: povray processes at once; slurm: jobs in the batch system at once (1.." +
                      std::to_string(kMaxWorkers) + ")")
      ->check(int_range(1, kMaxWorkers))
      ->capture_default_str();
  sub->add_option("--size", c.size, size_help())->capture_default_str();
  sub->add_option("--antialias", q.settings.antialias, "POV-Ray antialiasing threshold (0: off)")
      ->check(CLI::Range(0.0, 3.0));
  sub->add_option("--quality", q.settings.quality, "POV-Ray quality +Q (0..11)")
      ->check(int_range(0, 11))
      ->capture_default_str();
  sub->add_option("--photons", c.photons,
                  "declare povstream_photons 1 (on) or 0 (off): off drops the photons blocks of "
                  "Globals.inc's vis types")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  sub->add_option("--legend", c.legend,
                  "on: the DensFields' colour legends as the scene has them; off: none (declares "
                  "povstream_legends 0)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  sub->add_option("--stamp", c.stamp,
                  "on: the frame's step and time in a corner as the povray block's `stamp` says; off: none "
                  "(declares povstream_stamp 0)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  sub->add_option("--area-lights", q.settings.area_lights,
                  "N: each point light of the scene becomes a disc of NxN samples, a tenth of its distance "
                  "to the look-at point wide, for soft shadows (declares povstream_area_lights N); 0: point "
                  "lights as the scene has them")
      ->check(whole_number(server::area_lights_problem, "0 or 2.." + std::to_string(server::kMaxAreaLights)))
      ->capture_default_str();
  sub->add_option("--threads", q.settings.threads,
                  "POV-Ray threads per render (slurm: --cpus-per-task); 0: local cores / workers, slurm 1")
      ->check(int_range(0, 1024))
      ->capture_default_str();
  sub->add_option("--cam-settings", c.cam_settings,
                  "one camera's settings over the others: "
                  "N:size=WxH,antialias=A,quality=Q,photons=on|off,area_lights=L (any of the keys; repeatable)")
      ->allow_extra_args(false);
  sub->add_option("--order", c.order,
                  "which renders go first: in-order (oldest frame first) or newest-first (the latest frame)")
      ->check(CLI::IsMember({"in-order", "newest-first"}))
      ->capture_default_str();
  sub->add_option("--retries", q.retries,
                  "attempts again of a failed render (0.." + std::to_string(server::kMaxRetries) +
                      "), after the first attempts of the jobs already queued")
      ->check(int_range(0, server::kMaxRetries))
      ->capture_default_str();
  sub->add_option("--render-timeout", c.timeout_s, "seconds one attempt may take (slurm: the job's --time)")
      ->check(positive_up_to(7 * 24 * 3600.0))
      ->capture_default_str();
  sub->add_option("--partition", q.slurm.partition, "slurm: the partition of the render jobs");
  sub->add_option("--sbatch-arg", q.slurm.sbatch_args,
                  "slurm: an option for every sbatch (repeatable), e.g. --sbatch-arg=--account=proj")
      ->allow_extra_args(false);
  sub->add_option("--poll", c.poll_s, "slurm: seconds between squeue calls per job")
      ->check(positive_up_to(600))
      ->capture_default_str();
}

void finish_render_queue_options(RenderQueueCli& c, const std::string& backend_option) {
  auto& q = c.queue;
  try {
    q.backend = server::parse_backend(c.backend);
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError(backend_option, e.what());
  }
  std::tie(q.settings.width, q.settings.height) = parse_size(c.size);
  q.settings.photons = c.photons == "on";
  q.settings.legends = c.legend == "on";
  q.settings.stamp = c.stamp == "on";
  q.settings.timeout = std::chrono::milliseconds(static_cast<long long>(c.timeout_s * 1000));
  q.slurm.poll = std::chrono::milliseconds(static_cast<long long>(c.poll_s * 1000));
  q.order = c.order == "newest-first" ? server::RenderOrder::NewestFirst : server::RenderOrder::InOrder;
  for (const auto& text : c.cam_settings) {
    try {
      auto [cam, s] = server::parse_camera_settings(text);
      if (q.cameras.count(cam))
        throw std::invalid_argument("camera " + std::to_string(cam) + " is given twice");
      q.cameras[cam] = s;
    } catch (const std::invalid_argument& e) {
      throw CLI::ValidationError("--cam-settings", e.what());
    }
  }
}

}  // namespace povstream::cli
