#include "run_dir.hpp"

#include <cstdio>
#include <filesystem>

#include "povstream/server/manifest.hpp"

namespace povstream::server {
namespace fs = std::filesystem;

namespace {

bool allowed(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
         c == '+' || c == '-';
}

std::string normal(const fs::path& p) {
  return p.lexically_normal().string();
}

}  // namespace

std::string safe_run_name(const std::string& filename, std::string* why) {
  why->clear();
  std::size_t at = 0;
  while (at < filename.size() && filename[at] == '/') ++at;  // absolute: taken relative to the root
  const std::string rel = filename.substr(at);
  if (filename.empty()) return "";
  auto refuse = [&](const std::string& reason) {
    *why = "filename \"" + filename + "\" " + reason;
    return std::string();
  };
  if (rel.empty()) return refuse("names no directory");
  if (rel.size() > kMaxRunNameLength)
    return refuse("is longer than " + std::to_string(kMaxRunNameLength) + " bytes");
  std::string out;
  std::size_t start = 0;
  bool first = true;
  for (;;) {
    const std::size_t end = rel.find('/', start);
    const std::string part = rel.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (part.empty()) return refuse("has an empty path component");
    if (part == "." || part == "..") return refuse("has a '" + part + "' component");
    if (part.size() > kMaxRunNameComponent)
      return refuse("has a component longer than " + std::to_string(kMaxRunNameComponent) + " bytes");
    if (first && (part == "dat" || part == "res" || part == "png" || part == "log"))
      return refuse("names the " + part + "/ folder of a run directory");
    first = false;
    for (char c : part) out += allowed(c) ? c : '_';
    if (end == std::string::npos) break;
    out += '/';
    start = end + 1;
  }
  return out;
}

std::string run_dir_name(std::uint64_t run_id) {
  char s[32];
  std::snprintf(s, sizeof s, "run-%016llx", static_cast<unsigned long long>(run_id));
  return s;
}

bool holds_other_run(const std::string& dir, std::uint64_t run_id) {
  const ManifestFile m = Manifest::read_file(dir);
  if (!m.exists) return false;
  if (m.run) return *m.run != run_id;
  return !m.entries.empty();
}

bool holds_run(const std::string& dir, std::uint64_t run_id) {
  const ManifestFile m = Manifest::read_file(dir);
  return m.exists && m.run && *m.run == run_id;
}

RunDir choose_run_dir(const std::string& root, std::uint64_t run_id, const std::string& filename,
                      const std::function<bool(const std::string&)>& in_use) {
  RunDir d;
  std::string why;
  const std::string name = safe_run_name(filename, &why);
  const fs::path base = name.empty() ? fs::path(root) : fs::path(root) / name;
  if (!why.empty()) d.note = why + ": the run writes under " + root + " instead";
  std::string candidate = normal(base);
  if (in_use(candidate) || holds_other_run(candidate, run_id)) {
    const std::string fallback = normal(base / run_dir_name(run_id));
    d.note += (d.note.empty() ? "" : "; ") + candidate +
              (in_use(candidate) ? " is in use by another run" : " holds another run") + ": writing to " +
              fallback;
    candidate = fallback;
  }
  d.path = candidate;
  d.resume = holds_run(candidate, run_id);
  return d;
}

RunDir RunDirsInUse::claim(std::uint64_t run_id, const std::string& filename) {
  const RunDir d = choose_run_dir(root_, run_id, filename, [this, run_id](const std::string& p) {
    const auto it = run_of_.find(p);
    return it != run_of_.end() && it->second != run_id;
  });
  run_of_[d.path] = run_id;
  return d;
}

void RunDirsInUse::release(const std::string& path) {
  if (!path.empty()) run_of_.erase(path);
}

}  // namespace povstream::server
