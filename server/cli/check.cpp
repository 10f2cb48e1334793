#include <iostream>
#include <stdexcept>

#include "commands.hpp"
#include "povstream/config/parameter_file.hpp"
#include "povstream/config/povray_config.hpp"
#include "povstream/config/resources.hpp"
#include "povstream/scene/df3_tool.hpp"

namespace povstream::cli {

namespace {

// The exit codes of `povstream check`, the CLI's convention: 2 is a usage or configuration error, which
// includes a file that cannot be read (the path given is wrong); 1 (a runtime failure) is left to
// main()'s handler of unexpected exceptions.
constexpr int kValid = 0, kInvalid = 2;

std::string cells(const std::array<int, 3>& c) {
  return std::to_string(c[0]) + "," + std::to_string(c[1]) + "," + std::to_string(c[2]);
}

}  // namespace

Command add_check(CLI::App& app) {
  auto* sub = app.add_subcommand("check",
                                 "Validate a parameter file and print what povstream understood.\n"
                                 "Exit status: 0 valid, 2 invalid or unreadable file or bad command line.");
  struct Opts {
    std::string file, domain;
    double dx = 0;  // 0: the file's
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("FILE", o->file, "waLBerla parameter file with a povray block")->required();
  sub->add_option("--domain", o->domain,
                  "domain cells X,Y,Z (default: the solver's `domain` key in the file; a different value "
                  "than the file's is warned about)");
  sub->add_option("--dx", o->dx,
                  "the cell size the solver passes (povstream_open_dx; a waLBerla app's physical dx): values "
                  "without L are divided by it (default: the file's `dx`, else 1)")
      ->check(CLI::PositiveNumber);
  return {sub, [o] {
            try {
              const auto file = config::ParameterFile::load(o->file);
              const std::optional<config::Domain> found = config::find_domain(file);
              config::Domain d;
              std::string override_warning;
              if (!o->domain.empty()) {
                try {
                  d.cells = scene::parse_dims(o->domain);
                } catch (const std::invalid_argument& e) {
                  std::cerr << "povstream check: error: --domain: " << e.what() << "\n";
                  return kInvalid;
                }
                if (found) {
                  d.dx = found->dx;
                  if (found->cells != d.cells)
                    override_warning = found->where.str() + ": warning: --domain " + cells(d.cells) +
                                       " overrides the file's domain <" + cells(found->cells) +
                                       ">; the boxes below use " + cells(d.cells);
                }
              } else if (found) {
                d = *found;
              } else {
                std::cerr << o->file
                          << ": error: no domain size: pass --domain X,Y,Z or add `domain <X,Y,Z>;` to "
                          << "the solver's block\n";
                return kInvalid;
              }
              if (o->dx > 0) d.dx = o->dx;
              auto cfg = config::load_povray(file, d);
              config::check_resources(cfg, o->file, config::find_povray_library_path());
              if (!override_warning.empty()) cfg.warnings.insert(cfg.warnings.begin(), override_warning);
              std::cout << config::describe(file, cfg, d);
              return kValid;
            } catch (const config::ConfigError& e) {
              std::cerr << e.what() << "\n";
              return kInvalid;
            }
          }};
}

}  // namespace povstream::cli
