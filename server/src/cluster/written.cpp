#include "written.hpp"

#include "bytes_io.hpp"

namespace povstream::server::cluster {

void gather_written(Comm& c, WrittenFrame& w, std::vector<std::uint32_t>& checksums, std::string& error) {
  Bytes mine;
  if (c.rank() != 0) {
    BytesWriter out(mine);
    out.str(error);
    out.put<std::uint64_t>(w.bytes);
    out.put<std::uint64_t>(w.files.size());
    for (std::size_t i = 0; i < w.files.size(); ++i) {
      out.str(w.files[i]);
      out.put<std::uint32_t>(i < checksums.size() ? checksums[i] : 0);
    }
    out.put<std::uint64_t>(w.scene_files.size());
    for (const auto& f : w.scene_files) {
      out.str(f.path);
      out.str(f.text);
    }
    out.put<std::uint64_t>(w.problems.size());
    for (const auto& p : w.problems) out.str(p);
  }
  const std::vector<Bytes> all = c.gather(mine, 0);
  if (c.rank() != 0) return;
  for (std::size_t p = 1; p < all.size(); ++p) {
    BytesReader r(all[p]);
    const std::string e = r.str();
    if (error.empty() && !e.empty()) error = "server process " + std::to_string(p) + ": " + e;
    w.bytes += r.get<std::uint64_t>();
    for (auto n = r.get<std::uint64_t>(); n > 0; --n) {
      w.files.push_back(r.str());
      checksums.push_back(r.get<std::uint32_t>());
    }
    for (auto n = r.get<std::uint64_t>(); n > 0; --n) {
      SceneFile f;
      f.path = r.str();
      f.text = r.str();
      w.scene_files.push_back(std::move(f));
    }
    for (auto n = r.get<std::uint64_t>(); n > 0; --n)
      w.problems.push_back("server process " + std::to_string(p) + ": " + r.str());
  }
}

}  // namespace povstream::server::cluster
