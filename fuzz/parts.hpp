#pragma once
// How a fuzz input becomes the parts of one multipart ZeroMQ message: the bytes between separators, in
// order (part 0 the routing id, part 1 the Header, then the bulk). The separator is six bytes that
// neither protobuf framing nor parameter text produces by chance; the generator (make_seeds.cpp) writes
// real messages in this framing, and libFuzzer's mutations keep the parts apart.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>
#include <zmq.hpp>

namespace povstream::fuzz {

inline constexpr std::string_view kPartSeparator{"\xf5PART\xf5", 6};

inline std::vector<zmq::message_t> split_parts(const std::uint8_t* data, std::size_t size) {
  std::vector<zmq::message_t> parts;
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  std::size_t begin = 0;
  for (;;) {
    const std::size_t end = in.find(kPartSeparator, begin);
    const std::string_view part = in.substr(begin, end == std::string_view::npos ? end : end - begin);
    parts.emplace_back(part.data(), part.size());
    if (end == std::string_view::npos) return parts;
    begin = end + kPartSeparator.size();
  }
}

inline std::string join_parts(const std::vector<std::string>& parts) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (i) out += kPartSeparator;
    out += parts[i];
  }
  return out;
}

}  // namespace povstream::fuzz
