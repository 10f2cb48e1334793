#pragma once
// What the tests of the K-process server need around a stage: a frame cut into the shares of the
// server processes (as ingest on process p would hold it), one directory for every process, and the
// comparison of what K processes wrote with what one process writes.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "povstream/server/cluster/comm.hpp"
#include "povstream/server/frame.hpp"
#include "povstream/test/temp_dir.hpp"

namespace povstream::server::cluster::test {

// This process's share of `whole`: the payloads of the ranks share_of() gives it (the bulk is shared, not
// copied), written over `c`.
inline CompleteFrame share(const CompleteFrame& whole, Comm& c) {
  CompleteFrame f;
  f.frame = whole.frame;
  f.step = whole.step;
  f.ranks = whole.ranks;
  f.complete = whole.complete;
  f.comm = &c;
  for (const auto& [kind, list] : whole.payloads)
    for (const Payload& p : list)
      if (share_of(p.rank, whole.ranks, c.size()) == c.rank()) f.payloads[kind].push_back(p);
  f.ranks_heard = share_begin(c.rank() + 1, whole.ranks, c.size()) - share_begin(c.rank(), whole.ranks, c.size());
  return f;
}

// A temporary directory made by process 0, the same path on every process; removed by process 0.
class SharedDir {
 public:
  explicit SharedDir(Comm& c) {
    if (c.rank() == 0) dir_.emplace("povstream-cluster");
    const std::string mine = dir_ ? dir_->path().string() : std::string();
    const Bytes b = c.broadcast(Bytes(mine.begin(), mine.end()), 0);
    path_.assign(b.begin(), b.end());
  }
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& rel) const { return path_ + "/" + rel; }

 private:
  std::optional<povstream::test::TempDir> dir_;
  std::string path_;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every regular file under `dir`, relative to it, sorted.
inline std::vector<std::string> files_under(const std::string& dir) {
  std::vector<std::string> out;
  if (!std::filesystem::exists(dir)) return out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(std::filesystem::relative(e.path(), dir).string());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace povstream::server::cluster::test
