#pragma once
// The --preview options, the same on `serve` and `render`.
#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "povstream/server/preview.hpp"

namespace povstream::cli {

struct PreviewCli {
  server::PreviewOptions options;
  std::string size = "160x120";
  // After parsing: the size into the settings. Returns whether a preview was asked for.
  bool finish();
};

// Registers --preview DIR and its --preview-* settings on `sub`.
void add_preview_options(CLI::App* sub, PreviewCli& p);

}  // namespace povstream::cli
