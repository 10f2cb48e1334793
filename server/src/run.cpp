#include "povstream/server/run.hpp"

#include <stdexcept>

#include "povstream/config/parameter_file.hpp"

namespace povstream::server {

std::shared_ptr<const RunConfig> make_run_config(std::uint64_t run_id, std::uint64_t digest,
                                                 const std::string& path, const std::string& text,
                                                 const std::array<int, 3>& domain, double dx,
                                                 std::map<int, std::string> resources) {
  auto rc = std::make_shared<RunConfig>();
  rc->run_id = run_id;
  rc->digest = digest;
  rc->parameter_path = path;
  rc->parameter_text = text;
  rc->domain.cells = domain;
  rc->domain.dx = dx;
  if (!rc->domain.known() || !(dx > 0))
    throw std::invalid_argument("the Config message carries an invalid domain");
  rc->povray = config::load_povray(config::ParameterFile::parse(text, path), rc->domain);
  for (const auto& r : rc->povray.resources)
    if (!r.standard && !resources.count(r.index))
      throw std::invalid_argument("resource '" + r.file + "' (" + r.where.str() + ") did not arrive");
  for (const auto& [index, _] : resources) {
    bool declared = false;
    for (const auto& r : rc->povray.resources) declared |= !r.standard && r.index == index;
    if (!declared) throw std::invalid_argument("resource " + std::to_string(index) + " is not declared");
  }
  rc->resources = std::move(resources);
  return rc;
}

}  // namespace povstream::server
