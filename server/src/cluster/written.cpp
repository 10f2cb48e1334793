#include "written.hpp"

#include <cstring>
#include <stdexcept>

namespace povstream::server::cluster {
namespace {

void put(Bytes& b, std::uint64_t v) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
  b.insert(b.end(), p, p + sizeof v);
}
void put(Bytes& b, const std::string& s) {
  put(b, static_cast<std::uint64_t>(s.size()));
  b.insert(b.end(), s.begin(), s.end());
}

struct Reader {
  const Bytes& b;
  std::size_t at = 0;
  std::uint64_t u64() {
    std::uint64_t v = 0;
    if (at + sizeof v > b.size()) throw std::runtime_error("a written frame's summary from another server process is short");
    std::memcpy(&v, b.data() + at, sizeof v);
    at += sizeof v;
    return v;
  }
  std::string str() {
    const std::uint64_t n = u64();
    if (at + n > b.size()) throw std::runtime_error("a written frame's summary from another server process is short");
    std::string s(reinterpret_cast<const char*>(b.data() + at), n);
    at += n;
    return s;
  }
};

}  // namespace

void gather_written(Comm& c, WrittenFrame& w, std::vector<std::uint32_t>& checksums, std::string& error) {
  Bytes mine;
  if (c.rank() != 0) {
    put(mine, error);
    put(mine, w.bytes);
    put(mine, static_cast<std::uint64_t>(w.files.size()));
    for (std::size_t i = 0; i < w.files.size(); ++i) {
      put(mine, w.files[i]);
      put(mine, static_cast<std::uint64_t>(i < checksums.size() ? checksums[i] : 0));
    }
    put(mine, static_cast<std::uint64_t>(w.scene_files.size()));
    for (const auto& f : w.scene_files) {
      put(mine, f.path);
      put(mine, f.text);
    }
    put(mine, static_cast<std::uint64_t>(w.problems.size()));
    for (const auto& p : w.problems) put(mine, p);
  }
  const std::vector<Bytes> all = c.gather(mine, 0);
  if (c.rank() != 0) return;
  for (std::size_t p = 1; p < all.size(); ++p) {
    Reader r{all[p]};
    const std::string e = r.str();
    if (error.empty() && !e.empty()) error = "server process " + std::to_string(p) + ": " + e;
    w.bytes += r.u64();
    for (std::uint64_t n = r.u64(); n > 0; --n) {
      w.files.push_back(r.str());
      checksums.push_back(static_cast<std::uint32_t>(r.u64()));
    }
    for (std::uint64_t n = r.u64(); n > 0; --n) {
      SceneFile f;
      f.path = r.str();
      f.text = r.str();
      w.scene_files.push_back(std::move(f));
    }
    for (std::uint64_t n = r.u64(); n > 0; --n) w.problems.push_back("server process " + std::to_string(p) + ": " + r.str());
  }
}

}  // namespace povstream::server::cluster
