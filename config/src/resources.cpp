// Looking up resource files the way the adaptor (user files) and POV-Ray (standard includes) will.
#include "povstream/config/resources.hpp"

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "vocabulary.hpp"

namespace povstream::config {

namespace fs = std::filesystem;

namespace {

bool readable_file(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return false;
  std::ifstream in(p, std::ios::binary);
  return bool(in);
}

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

std::string unquote(std::string s) {
  s = trim(s);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  return s;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string quoted_list(const std::vector<std::string>& paths) {
  std::string out;
  for (const std::string& p : paths) out += (out.empty() ? "'" : ", '") + p + "'";
  return out;
}

}  // namespace

std::vector<std::string> user_resource_candidates(const std::string& file,
                                                  const std::string& parameter_file) {
  // The rule of adaptor/src/resources.cpp (read_resources): keep the two in step.
  std::vector<std::string> out{file};
  const fs::path base = fs::path(parameter_file).parent_path();
  if (fs::path(file).is_relative() && !base.empty()) out.push_back((base / file).string());
  return out;
}

PovrayLibraryPath read_povray_ini(const std::string& path) {
  PovrayLibraryPath lib;
  std::ifstream in(path);
  if (!in) return lib;
  lib.ini = path;
  const char* home = std::getenv("HOME");
  for (std::string line; std::getline(in, line);) {
    line = trim(line);
    if (line.empty() || line[0] == ';') continue;  // INI comments
    std::string dir;
    if (line.size() > 2 && line[0] == '+' && (line[1] == 'L' || line[1] == 'l')) {
      dir = unquote(line.substr(2));
    } else {
      const std::size_t eq = line.find('=');
      if (eq == std::string::npos || lower(trim(line.substr(0, eq))) != "library_path") continue;
      dir = unquote(line.substr(eq + 1));
    }
    // POV-Ray expands %HOME% in its Unix INI files.
    const std::size_t h = dir.find("%HOME%");
    if (h != std::string::npos && home) dir.replace(h, 6, home);
    if (!dir.empty()) lib.dirs.push_back(dir);
  }
  return lib;
}

PovrayLibraryPath find_povray_library_path() {
  std::vector<std::string> candidates;
  if (const char* ini = std::getenv("POVINI"); ini && *ini) candidates.emplace_back(ini);
  if (const char* home = std::getenv("HOME"); home && *home)
    candidates.push_back(std::string(home) + "/.povray/3.7/povray.ini");
  candidates.emplace_back("/etc/povray/3.7/povray.ini");
  candidates.emplace_back("/usr/local/etc/povray/3.7/povray.ini");
  for (const std::string& c : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(c, ec)) return read_povray_ini(c);
  }
  return {};
}

void check_resources(PovrayConfig& config, const std::string& parameter_file,
                     const PovrayLibraryPath& library) {
  for (Resource& r : config.resources) {
    if (!r.standard) {
      const std::vector<std::string> tried = user_resource_candidates(r.file, parameter_file);
      for (const std::string& p : tried)
        if (readable_file(p)) {
          r.lookup = "found: " + p;
          break;
        }
      if (r.lookup.empty())
        throw ConfigError(r.where, "resource file '" + r.file + "' not found (tried " + quoted_list(tried) +
                                       "): the adaptor cannot send it and refuses to open");
      continue;
    }
    if (library.ini.empty()) {
      r.lookup = "not looked up: no povray.ini found, so POV-Ray's include path is not known here";
      continue;
    }
    for (const std::string& dir : library.dirs) {
      const fs::path p = fs::path(dir) / r.file;
      if (readable_file(p)) {
        r.lookup = "found in POV-Ray's include path: " + p.string();
        break;
      }
    }
    if (r.lookup.empty()) {
      r.lookup = "not in POV-Ray's include path (Library_Path of " + library.ini + ")";
      config.warnings.push_back(detail::warning_at(
          r.where, "POV-Ray standard include \"" + r.file + "\" is not in POV-Ray's include path (" +
                       (library.dirs.empty() ? std::string("no Library_Path") : quoted_list(library.dirs)) +
                       " from " + library.ini +
                       "): rendering fails unless it is in the output directory or the render host has it"));
    }
  }
}

}  // namespace povstream::config
