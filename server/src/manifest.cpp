#include "povstream/server/manifest.hpp"

#include <sys/stat.h>
#include <zlib.h>

#include <algorithm>
#include <limits>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/scene_writer.hpp"

namespace povstream::server {
namespace {

constexpr const char* kRunLine = "# povstream manifest: run ";
constexpr const char* kColumns = "# frame\tstep\tranks\tstatus\tfiles\tbytes\tchecksums";

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t at = 0;
  for (;;) {
    const std::size_t end = s.find(sep, at);
    out.push_back(s.substr(at, end == std::string::npos ? std::string::npos : end - at));
    if (end == std::string::npos) return out;
    at = end + 1;
  }
}

template <typename T>
bool number(const std::string& s, T* v, int base = 10) {
  if (s.empty()) return false;
  std::istringstream in(s);
  if (base == 16) in >> std::hex;
  in >> *v;
  return in && in.peek() == EOF;
}

// A line of the current format (7 tab-separated columns); false if it is not one.
bool parse_line(const std::string& line, ManifestEntry* e) {
  const auto c = split(line, '\t');
  if (c.size() != 7) return false;
  if (!number(c[0], &e->frame) || !number(c[1], &e->step) || !number(c[5], &e->bytes)) return false;
  const auto r = split(c[2], '/');
  if (r.size() != 2 || !number(r[0], &e->ranks_heard) || !number(r[1], &e->ranks)) return false;
  if (c[3] != "complete" && c[3] != "incomplete") return false;
  e->complete = c[3] == "complete";
  if (c[4] != "-") e->paths = split(c[4], ',');
  e->files = e->paths.size();
  if (c[6] != "-")
    for (const auto& x : split(c[6], ',')) {
      std::uint32_t v = 0;
      if (x.size() != 8 || !number(x, &v, 16)) return false;
      e->checksums.push_back(v);
    }
  return e->checksums.empty() || e->checksums.size() == e->paths.size();
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s.empty() ? "-" : s;
}

}  // namespace

const std::map<std::uint64_t, ManifestEntry>& Manifest::resume() {
  for (auto& e : read_file(out_).entries) entries_[e.frame] = std::move(e);
  return entries_;
}

void Manifest::add(const ManifestEntry& e) {
  entries_[e.frame] = e;
  write();
}

void Manifest::write() const {
  scene::write_text_atomic(out_, "manifest.tsv", text(run_, entries_));
}

std::string Manifest::text(std::optional<std::uint64_t> run,
                           const std::map<std::uint64_t, ManifestEntry>& es) {
  std::ostringstream s;
  if (run) {
    char id[17];
    std::snprintf(id, sizeof id, "%016llx", static_cast<unsigned long long>(*run));
    s << kRunLine << id << '\n';
  }
  s << kColumns << '\n';
  for (const auto& [f, m] : es) {
    std::string sums;
    for (std::uint32_t c : m.checksums) {
      char x[9];
      std::snprintf(x, sizeof x, "%08x", static_cast<unsigned>(c));
      sums += (sums.empty() ? "" : ",") + std::string(x);
    }
    s << m.frame << '\t' << m.step << '\t' << m.ranks_heard << '/' << m.ranks << '\t'
      << (m.complete ? "complete" : "incomplete") << '\t' << join(m.paths) << '\t' << m.bytes << '\t'
      << (sums.empty() ? "-" : sums) << '\n';
  }
  return s.str();
}

ManifestFile Manifest::parse(const std::string& text) {
  ManifestFile out;
  out.exists = true;
  std::istringstream in(text);
  std::string line;
  std::map<std::uint64_t, std::size_t> at;  // a frame listed twice: the later line wins
  while (std::getline(in, line)) {
    if (line.rfind(kRunLine, 0) == 0) {
      std::uint64_t id = 0;
      if (number(line.substr(std::strlen(kRunLine)), &id, 16)) out.run = id;
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    ManifestEntry e;
    if (!parse_line(line, &e)) {
      // The format before run manifests: frame step files bytes.
      e = ManifestEntry{};
      std::istringstream l(line);
      if (!(l >> e.frame >> e.step >> e.files >> e.bytes)) continue;
    }
    if (const auto it = at.find(e.frame); it != at.end()) {
      out.entries[it->second] = std::move(e);
    } else {
      at[e.frame] = out.entries.size();
      out.entries.push_back(std::move(e));
    }
  }
  return out;
}

ManifestFile Manifest::read_file(const std::string& out_dir) {
  std::string text;
  try {
    text = scene::read_file(out_dir + "/manifest.tsv");
  } catch (const std::runtime_error&) {
    return {};  // absent or unreadable: no manifest
  }
  return parse(text);
}

std::vector<ManifestEntry> Manifest::read(const std::string& out_dir) {
  return read_file(out_dir).entries;
}

std::optional<std::chrono::system_clock::time_point> written_time(const std::string& out_dir,
                                                                  const ManifestEntry& e) {
  std::optional<std::chrono::system_clock::time_point> newest;
  for (const auto& p : e.paths) {
    struct stat st {};
    if (::stat((out_dir + "/" + p).c_str(), &st) != 0) continue;
    const auto t = std::chrono::system_clock::from_time_t(st.st_mtime);
    if (!newest || t > *newest) newest = t;
  }
  return newest;
}

std::uint32_t file_crc32(const std::string& path) {
  return file_crc32(path, 0, std::numeric_limits<std::uint64_t>::max());
}

std::uint32_t file_crc32(const std::string& path, std::uint64_t offset, std::uint64_t size) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error("cannot read " + path + " for its checksum: " + std::strerror(errno));
  bool bad = offset > 0 && ::fseeko(f, static_cast<off_t>(offset), SEEK_SET) != 0;
  uLong crc = crc32(0L, Z_NULL, 0);
  std::vector<unsigned char> buf(std::min<std::uint64_t>(size, 1 << 20));
  while (!bad && size > 0) {
    const std::size_t n = std::fread(buf.data(), 1, std::min<std::uint64_t>(size, buf.size()), f);
    if (n == 0) break;
    crc = crc32(crc, buf.data(), static_cast<uInt>(n));
    size -= n;
  }
  bad = bad || std::ferror(f);
  std::fclose(f);
  if (bad) throw std::runtime_error("cannot read " + path + " for its checksum");
  return static_cast<std::uint32_t>(crc);
}

std::uint32_t bytes_crc32(const void* data, std::size_t size) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths: feed it in pieces.
  const auto* p = static_cast<const Bytef*>(data);
  for (std::size_t at = 0; at < size; at += 1u << 30) {
    const std::size_t n = std::min<std::size_t>(size - at, 1u << 30);
    crc = crc32(crc, p + at, static_cast<uInt>(n));
  }
  return static_cast<std::uint32_t>(crc);
}

std::uint32_t text_crc32(const std::string& text) {
  return bytes_crc32(text.data(), text.size());
}

std::uint32_t crc32_join(std::uint32_t a, std::uint32_t b, std::uint64_t b_size) {
  return static_cast<std::uint32_t>(crc32_combine(a, b, static_cast<z_off_t>(b_size)));
}

}  // namespace povstream::server
