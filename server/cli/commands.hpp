#pragma once
// The subcommands of `povstream`; each registers itself on the CLI11 app and runs when chosen.
#include <CLI/CLI.hpp>
#include <functional>

namespace povstream::cli {

// A subcommand and what it does when chosen; the action's return value is the exit code.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command add_serve(CLI::App& app);
Command add_render(CLI::App& app);
Command add_movie(CLI::App& app);
Command add_df3(CLI::App& app);
Command add_check(CLI::App& app);
Command add_cells(CLI::App& app);

// "640x480" -> {640, 480}.
std::pair<int, int> parse_size(const std::string& text);

}  // namespace povstream::cli
