// povstream: the server and the offline tools on the same code.
#include <spdlog/spdlog.h>

#include <iostream>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "povstream: in-transit POV-Ray visualization for block-structured fluid solvers.\n"
      "Solvers stream through the adaptor to `povstream serve`, which writes the waLBerla POV-Ray scene\n"
      "(Globals.inc, Cam<N>.pov, dat/, res/, png/) and optionally renders it.",
      "povstream"};
  app.require_subcommand(1);
  spdlog::set_pattern("[%H:%M:%S.%e] [povstream] [%^%l%$] %v");
  using namespace povstream::cli;
  const Command commands[] = {add_serve(app), add_render(app), add_movie(app),
                              add_df3(app),   add_check(app),  add_cells(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  for (const auto& c : commands)
    if (c.app->parsed()) {
      try {
        return c.run();
      } catch (const std::exception& e) {
        std::cerr << "povstream " << c.app->get_name() << ": error: " << e.what() << "\n";
        return 1;
      }
    }
  return 1;
}
