// povstream: the server and the offline tools on the same code.
#include <spdlog/spdlog.h>

#include <cstring>
#include <iostream>

#include "commands.hpp"

namespace {

const char* const kExitStatus =
    "Exit status (every subcommand): 0 success; 1 the work was started and failed; 2 usage or\n"
    "configuration error (bad command line, parameter file or input; nothing was done). `serve` stops\n"
    "cleanly on the first SIGINT/SIGTERM (exit 0); `render` stops its povray processes and exits 130\n"
    "(SIGINT) or 143 (SIGTERM); a second signal ends either at once with that status.\n"
    "Outputs are created with any missing directories; inputs must exist.";

}  // namespace

int main(int argc, char** argv) {
  using namespace povstream::cli;
  CLI::App app{
      "povstream: in-transit POV-Ray visualization for block-structured fluid solvers.\n"
      "Solvers stream through the adaptor to `povstream serve`, which writes the waLBerla POV-Ray scene\n"
      "(Globals.inc, Cam<N>.pov, dat/, res/, png/) and optionally renders it.",
      "povstream"};
  app.require_subcommand(1);
  spdlog::set_pattern("[%H:%M:%S.%e] [povstream] [%^%l%$] %v");
  const Command commands[] = {add_serve(app), add_render(app), add_movie(app), add_df3(app),
                              add_check(app), add_cells(app),  add_mesh(app),  add_keygen(app)};
  for (const auto& c : commands)
    c.app->footer(c.app->get_footer().empty() ? kExitStatus : c.app->get_footer() + "\n\n" + kExitStatus);
  // Only now: CLI11 copies the app's footer into every subcommand made after it is set, and the loop above
  // would add it a second time.
  app.footer(kExitStatus);
  std::string names;
  for (const auto& c : commands) names += (names.empty() ? "" : ", ") + c.app->get_name();
  // CLI11 would say "A subcommand is required" for a misspelt one too.
  if (argc < 2 || argv[1][0] != '-') {
    bool known = false;
    for (const auto& c : commands) known |= argc >= 2 && c.app->get_name() == argv[1];
    if (!known) {
      if (argc < 2)
        std::cerr << "povstream: a subcommand is required: " << names << " (see povstream --help)\n";
      else
        std::cerr << "povstream: unknown subcommand '" << argv[1] << "'; the subcommands are " << names
                  << " (see povstream --help)\n";
      return kExitUsage;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    std::cerr << "povstream " << argv[1] << ": error: " << e.what()
              << "\nRun with --help for more information.\n";
    return kExitUsage;
  }
  for (const auto& c : commands)
    if (c.app->parsed()) {
      try {
        return c.run();
      } catch (const UsageError& e) {
        std::cerr << "povstream " << c.app->get_name() << ": error: " << e.what() << "\n";
        return kExitUsage;
      } catch (const CLI::ValidationError& e) {
        std::cerr << "povstream " << c.app->get_name() << ": error: " << e.what() << "\n";
        return kExitUsage;
      } catch (const std::exception& e) {
        std::cerr << "povstream " << c.app->get_name() << ": error: " << e.what() << "\n";
        return kExitFailed;
      }
    }
  return kExitUsage;
}
