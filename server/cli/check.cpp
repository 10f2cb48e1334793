#include <iostream>

#include "commands.hpp"
#include "povstream/config/parameter_file.hpp"
#include "povstream/config/povray_config.hpp"
#include "povstream/scene/df3_tool.hpp"

namespace povstream::cli {

Command add_check(CLI::App& app) {
  auto* sub = app.add_subcommand("check", "Validate a parameter file and print what povstream understood");
  struct Opts {
    std::string file, domain;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("FILE", o->file, "waLBerla parameter file with a povray block")->required();
  sub->add_option("--domain", o->domain,
                  "domain cells X,Y,Z (default: the solver's `domain` key in the file)");
  return {sub, [o] {
            try {
              const auto file = config::ParameterFile::load(o->file);
              config::Domain d;
              if (!o->domain.empty()) {
                d.cells = scene::parse_dims(o->domain);
                if (auto found = config::find_domain(file)) d.dx = found->dx;
              } else if (auto found = config::find_domain(file)) {
                d = *found;
              } else {
                std::cerr << o->file
                          << ": error: no domain size: pass --domain X,Y,Z or add `domain <X,Y,Z>;` to "
                          << "the solver's block\n";
                return 2;
              }
              const auto cfg = config::load_povray(file, d);
              std::cout << config::describe(file, cfg, d);
              return 0;
            } catch (const config::ConfigError& e) {
              std::cerr << e.what() << "\n";
              return 2;
            }
          }};
}

}  // namespace povstream::cli
