#include "povstream/server/manifest.hpp"

#include <fstream>
#include <sstream>

#include "povstream/scene/scene_writer.hpp"

namespace povstream::server {

void Manifest::add(const ManifestEntry& e) {
  entries_[e.frame] = e;
  write();
}

void Manifest::write() const {
  std::ostringstream s;
  s << "# frame\tstep\tfiles\tbytes\n";
  for (const auto& [f, m] : entries_)
    s << m.frame << '\t' << m.step << '\t' << m.files << '\t' << m.bytes << '\n';
  scene::write_text_atomic(out_, "manifest.tsv", s.str());
}

std::vector<ManifestEntry> Manifest::read(const std::string& out_dir) {
  std::vector<ManifestEntry> out;
  std::ifstream in(out_dir + "/manifest.tsv");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream l(line);
    ManifestEntry e;
    if (l >> e.frame >> e.step >> e.files >> e.bytes) out.push_back(e);
  }
  return out;
}

}  // namespace povstream::server
