#include "povstream/server/cluster/comm.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "povstream/scene/atomic_file.hpp"
#include "povstream/server/frame.hpp"
#include "povstream/server/manifest.hpp"

namespace povstream::server::cluster {

std::uint32_t SelfComm::write_file(const std::string& path, std::uint64_t size,
                                  const std::vector<FilePiece>& pieces) {
  std::vector<std::uint8_t> body(size, 0);
  for (const FilePiece& p : pieces) {
    if (p.offset + p.size > size)
      throw std::runtime_error(path + ": a piece of " + std::to_string(p.size) + " bytes at " +
                               std::to_string(p.offset) + " lies beyond the file's " + std::to_string(size));
    if (p.size) std::memcpy(body.data() + p.offset, p.data, p.size);
  }
  scene::write_file_atomic(path, body.data(), body.size());
  return bytes_crc32(body.data(), body.size());
}

Comm& self() {
  static SelfComm one;
  return one;
}

}  // namespace povstream::server::cluster

namespace povstream::server {

// Here rather than in frame.cpp: the fuzz tree builds frame.cpp without the scene library.
cluster::Comm& CompleteFrame::processes() const {
  return comm ? *comm : cluster::self();
}

}  // namespace povstream::server
