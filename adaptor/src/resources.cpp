#include "resources.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "povstream/adaptor.hpp"
#include "povstream/config/resources.hpp"

namespace povstream::adaptor {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<wire::Resource> read_resources(const config::PovrayConfig& cfg,
                                           const std::string& parameter_file) {
  namespace fs = std::filesystem;
  std::vector<wire::Resource> out;
  for (const auto& r : cfg.resources) {
    if (r.standard) continue;
    // The same places `povstream check` looks in (config::user_resource_candidates).
    const std::vector<std::string> tried = config::user_resource_candidates(r.file, parameter_file);
    std::string content;
    bool found = false;
    for (const auto& p : tried) {
      std::error_code ec;
      if (fs::is_regular_file(p, ec)) {
        content = read_file(p);
        found = true;
        break;
      }
    }
    if (!found) {
      std::string paths;
      for (const auto& p : tried) paths += (paths.empty() ? "'" : ", '") + p + "'";
      throw AdaptorError(r.where.str() + ": resource file '" + r.file + "' not found (tried " + paths + ")");
    }
    wire::Resource w;
    w.set_index(static_cast<std::uint32_t>(r.index));
    w.set_file(r.file);
    w.set_content(std::move(content));
    out.push_back(std::move(w));
  }
  return out;
}

}  // namespace povstream::adaptor
