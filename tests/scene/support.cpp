#include "support.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace povstream::scene::test {

namespace fs = std::filesystem;

std::string fixture_path(const std::string& name) {
  return std::string(POVSTREAM_SCENE_FIXTURES) + "/" + name;
}

std::string fixture(const std::string& name) {
  return read_bytes(fixture_path(name));
}

std::string shared_dir() {
  return POVSTREAM_SHARED_DIR;
}

std::string seed_listings_missing() {
  const std::string dir = shared_dir() + "/seed/listings";
  std::error_code ec;
  if (fs::is_directory(dir, ec)) return "";
  return "the report's listings are not at " + dir +
         " (POVSTREAM_SHARED_DIR): conformance check against them skipped";
}

std::string seed_listing(const std::string& name) {
  return read_bytes(shared_dir() + "/seed/listings/" + name);
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_bytes(const std::string& path, const std::string& bytes) {
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  if (!out) throw std::runtime_error("cannot write " + path);
}

std::vector<std::string> list_files(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<std::string> sdl_tokens(const std::string& s) {
  std::vector<std::string> out;
  std::size_t i = 0;
  const std::size_t n = s.size();
  auto ident = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  while (i < n) {
    const char c = s[i];
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else if (c == '/' && i + 1 < n && s[i + 1] == '/') {
      while (i < n && s[i] != '\n') ++i;
    } else if (c == '/' && i + 1 < n && s[i + 1] == '*') {
      const auto e = s.find("*/", i + 2);
      i = e == std::string::npos ? n : e + 2;
    } else if (c == '"') {
      std::size_t j = i + 1;
      while (j < n && s[j] != '"') j += s[j] == '\\' ? 2 : 1;
      out.push_back(s.substr(i, j + 1 - i));
      i = j + 1;
    } else if (std::isdigit(static_cast<unsigned char>(c)) ||
               (c == '.' && i + 1 < n && std::isdigit(static_cast<unsigned char>(s[i + 1])))) {
      std::size_t j = i;
      while (j < n && (std::isdigit(static_cast<unsigned char>(s[j])) || s[j] == '.')) ++j;
      if (j < n && (s[j] == 'e' || s[j] == 'E')) {
        std::size_t k = j + 1;
        if (k < n && (s[k] == '+' || s[k] == '-')) ++k;
        if (k < n && std::isdigit(static_cast<unsigned char>(s[k]))) {
          j = k;
          while (j < n && std::isdigit(static_cast<unsigned char>(s[j]))) ++j;
        }
      }
      out.push_back(s.substr(i, j - i));
      i = j;
    } else if (ident(c) || (c == '#' && i + 1 < n && std::isalpha(static_cast<unsigned char>(s[i + 1])))) {
      std::size_t j = i + 1;
      while (j < n && ident(s[j])) ++j;
      out.push_back(s.substr(i, j - i));
      i = j;
    } else {
      out.push_back(std::string(1, c));
      ++i;
    }
  }
  return out;
}

std::string join(const std::vector<std::string>& tokens) {
  std::string s;
  for (const auto& t : tokens) {
    if (!s.empty()) s += ' ';
    s += t;
  }
  return s;
}

bool contains_tokens(const std::string& text, const std::string& part) {
  return (" " + join(sdl_tokens(text)) + " ").find(" " + join(sdl_tokens(part)) + " ") != std::string::npos;
}

bool replace_once(std::vector<std::string>& tokens, const std::vector<std::string>& from,
                  const std::vector<std::string>& to) {
  auto it = std::search(tokens.begin(), tokens.end(), from.begin(), from.end());
  if (it == tokens.end()) return false;
  if (std::search(it + 1, tokens.end(), from.begin(), from.end()) != tokens.end()) return false;
  const auto at = it - tokens.begin();
  tokens.erase(it, it + static_cast<std::ptrdiff_t>(from.size()));
  tokens.insert(tokens.begin() + at, to.begin(), to.end());
  return true;
}

Image::Pixel Image::mean(int col, int row, int r) const {
  double s[3] = {0, 0, 0};
  int count = 0;
  for (int y = std::max(0, row - r); y <= std::min(height - 1, row + r); ++y)
    for (int x = std::max(0, col - r); x <= std::min(width - 1, col + r); ++x) {
      const std::size_t i = (std::size_t(y) * std::size_t(width) + std::size_t(x)) * 3;
      for (int c = 0; c < 3; ++c) s[c] += rgb[i + c];
      ++count;
    }
  if (count == 0) throw std::out_of_range("pixel outside the image");
  return {s[0] / count, s[1] / count, s[2] / count};
}

Image read_ppm(const std::string& path) {
  const std::string d = read_bytes(path);
  std::size_t i = 0;
  auto skip = [&] {
    while (i < d.size()) {
      if (std::isspace(static_cast<unsigned char>(d[i]))) {
        ++i;
      } else if (d[i] == '#') {
        while (i < d.size() && d[i] != '\n') ++i;
      } else {
        break;
      }
    }
  };
  auto number = [&] {
    skip();
    long v = 0;
    bool any = false;
    while (i < d.size() && std::isdigit(static_cast<unsigned char>(d[i]))) {
      v = v * 10 + (d[i++] - '0');
      any = true;
    }
    if (!any) throw std::runtime_error(path + ": bad PPM header");
    return v;
  };
  if (d.compare(0, 2, "P6") != 0) throw std::runtime_error(path + ": not a binary PPM (P6)");
  i = 2;
  Image img;
  img.width = int(number());
  img.height = int(number());
  const long maxval = number();
  ++i;  // the single whitespace after maxval
  const std::size_t n = std::size_t(img.width) * std::size_t(img.height) * 3;
  const int bytes = maxval > 255 ? 2 : 1;
  if (d.size() < i + n * bytes) throw std::runtime_error(path + ": truncated PPM");
  img.rgb.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    long v = bytes == 2 ? (long(std::uint8_t(d[i + 2 * k])) << 8) | std::uint8_t(d[i + 2 * k + 1])
                        : long(std::uint8_t(d[i + k]));
    img.rgb[k] = static_cast<std::uint8_t>((v * 255 + maxval / 2) / maxval);
  }
  return img;
}

PovrayRun run_povray(const std::string& dir, const std::string& args) {
  const std::string log = dir + "/povray.log";
  const std::string cmd = "cd '" + dir + "' && '" + std::string(POVRAY_EXECUTABLE) + "' -D " + args + " > '" +
                          log + "' 2>&1 < /dev/null";
  const int status = std::system(cmd.c_str());
  PovrayRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  try {
    r.log = read_bytes(log);
  } catch (const std::exception&) {
  }
  return r;
}

}  // namespace povstream::scene::test
