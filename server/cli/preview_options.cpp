#include "preview_options.hpp"

#include "commands.hpp"

namespace povstream::cli {

bool PreviewCli::finish() {
  std::tie(options.settings.width, options.settings.height) = parse_size(size, "--preview-size");
  return !options.dir.empty();
}

void add_preview_options(CLI::App* sub, PreviewCli& p) {
  auto& o = p.options;
  const std::string group = "Preview";
  sub->add_option("--preview", o.dir,
                  "write a fast preview of each frame to DIR: latest.png, strip/, latest.json and index.html "
                  "(open it in a browser; it reloads itself). Created if missing")
      ->check(not_empty("name a directory for the preview"))
      ->type_name("DIR")
      ->group(group);
  sub->add_option("--preview-size", p.size, "preview image size WIDTHxHEIGHT")
      ->capture_default_str()
      ->group(group);
  sub->add_option("--preview-quality", o.settings.quality,
                  "preview POV-Ray quality +Q (0..11; below 9 POV-Ray draws no media, so no DensField)")
      ->check(int_range(0, 11))
      ->capture_default_str()
      ->group(group);
  sub->add_option("--preview-antialias", o.settings.antialias, "preview antialiasing threshold (0: off)")
      ->check(CLI::Range(0.0, 3.0))
      ->capture_default_str()
      ->group(group);
  sub->add_flag("--preview-photons", o.settings.photons,
                "keep the scene's photons in the preview (off by default: they are slow)")
      ->group(group);
  sub->add_option("--preview-camera", o.camera, "camera of the preview (default: the lowest number)")
      ->check(int_range(0, 1 << 20))
      ->group(group);
  sub->add_option("--preview-strip", o.strip,
                  "previews kept in DIR/strip, the latest included (1.." +
                      std::to_string(server::kMaxPreviewStrip) + ")")
      ->check(int_range(1, static_cast<long long>(server::kMaxPreviewStrip)))
      ->capture_default_str()
      ->group(group);
  sub->add_option("--preview-refresh", o.refresh_s, "seconds between the page's reloads (1..3600)")
      ->check(int_range(1, 3600))
      ->capture_default_str()
      ->group(group);
}

}  // namespace povstream::cli
