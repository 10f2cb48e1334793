#include "povstream/config/curve_keys.hpp"

#include <sys/stat.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "excerpt.hpp"

namespace povstream::config {
namespace {

constexpr std::string_view kZ85 =
    "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";

int z85_value(char c) {
  const auto p = kZ85.find(c);
  return p == std::string_view::npos ? -1 : static_cast<int>(p);
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

[[noreturn]] void fail(const std::string& path, int line, const std::string& why) {
  throw KeyFileError(path + (line > 0 ? ":" + std::to_string(line) : "") + ": " + why);
}

// Reads a whole key file; refuses what cannot be a key file (a directory, something huge).
std::string slurp(const std::string& path, const char* what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    fail(path, 0, std::string("cannot read ") + what + ": " + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) fail(path, 0, std::string("is a directory, not ") + what);
  if (st.st_size > (1 << 20)) fail(path, 0, std::string("is larger than 1 MiB: not ") + what);
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, 0, std::string("cannot read ") + what + ": " + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string_view> lines_of(std::string_view text) {
  std::vector<std::string_view> lines;
  while (!text.empty()) {
    const auto nl = text.find('\n');
    lines.push_back(text.substr(0, nl));
    if (nl == std::string_view::npos) break;
    text.remove_prefix(nl + 1);
  }
  return lines;
}

std::string quoted(std::string_view s) {
  return "'" + detail::excerpt(std::string(s)) + "'";
}

}  // namespace

std::string z85_key_problem(std::string_view text) {
  if (text.size() != kZ85KeyChars)
    return "is " + std::to_string(text.size()) + " characters long; a CURVE key in Z85 is " +
           std::to_string(kZ85KeyChars);
  for (std::size_t i = 0; i < text.size(); ++i)
    if (z85_value(text[i]) < 0) return "has a character that is not Z85 at position " + std::to_string(i + 1);
  for (std::size_t i = 0; i < text.size(); i += 5) {
    std::uint64_t v = 0;
    for (std::size_t j = 0; j < 5; ++j) v = v * 85 + static_cast<std::uint64_t>(z85_value(text[i + j]));
    if (v > 0xffffffffull)
      return "is not valid Z85 (characters " + std::to_string(i + 1) + ".." + std::to_string(i + 5) +
             " exceed 32 bits)";
  }
  return "";
}

std::vector<std::uint8_t> z85_decode_key(std::string_view text) {
  std::vector<std::uint8_t> out;
  out.reserve(32);
  for (std::size_t i = 0; i + 5 <= text.size(); i += 5) {
    std::uint64_t v = 0;
    for (std::size_t j = 0; j < 5; ++j) v = v * 85 + static_cast<std::uint64_t>(z85_value(text[i + j]));
    for (int b = 3; b >= 0; --b) out.push_back(static_cast<std::uint8_t>(v >> (8 * b)));
  }
  return out;
}

KeyFile parse_key_file(const std::string& text, const std::string& path) {
  KeyFile k;
  k.path = path;
  int secret_line = 0;
  const auto lines = lines_of(text);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const int n = static_cast<int>(i) + 1;
    const std::string_view l = trim(lines[i]);
    if (l.empty() || l.front() == '#') continue;
    const auto eq = l.find('=');
    const std::string_view name = trim(l.substr(0, eq == std::string_view::npos ? 0 : eq));
    if (eq == std::string_view::npos || (name != "public-key" && name != "secret-key")) {
      if (z85_key_problem(l.substr(0, std::min(l.size(), kZ85KeyChars))).empty())
        fail(path, n,
             "a bare key, not 'secret-key = KEY': this looks like a public-key file (PREFIX.pub); a key "
             "file is the PREFIX.key that `povstream keygen --out PREFIX` wrote");
      fail(path, n, "expected 'public-key = KEY' or 'secret-key = KEY', found " + quoted(l));
    }
    const std::string_view value = trim(l.substr(eq + 1));
    if (const std::string why = z85_key_problem(value); !why.empty())
      // A secret key, even a broken one, is never echoed.
      fail(path, n, std::string(name) + (name == "public-key" ? " " + quoted(value) : "") + " " + why);
    std::string& slot = name == "public-key" ? k.public_key : k.secret_key;
    int& where = name == "public-key" ? k.public_line : secret_line;
    if (!slot.empty())
      fail(path, n, std::string(name) + " given twice (first at line " + std::to_string(where) + ")");
    slot = std::string(value);
    where = n;
  }
  if (k.secret_key.empty())
    fail(path, 0,
         "no 'secret-key = KEY' line: a key file is the PREFIX.key that `povstream keygen --out PREFIX` "
         "wrote (PREFIX.pub holds only the public key)");
  return k;
}

KeyFile read_key_file(const std::string& path) {
  KeyFile k = parse_key_file(slurp(path, "a key file"), path);
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && (st.st_mode & 077)) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    k.warnings.push_back(path + " holds a secret key but others may read it (mode " + mode + "); chmod 600 " +
                         path);
  }
  return k;
}

std::vector<AllowedKey> parse_allow_list(const std::string& text, const std::string& path) {
  std::vector<AllowedKey> keys;
  const auto lines = lines_of(text);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const int n = static_cast<int>(i) + 1;
    const std::string_view l = trim(lines[i]);
    if (l.empty()) continue;
    const auto space = l.find_first_of(" \t");
    // No key starts with '#' (it is Z85's largest digit: a group starting with it exceeds 32 bits).
    if (l.front() == '#') continue;
    const std::string_view word = l.substr(0, space);
    const std::string why = z85_key_problem(word);
    if (l.find("secret-key") != std::string_view::npos)
      fail(path, n,
           "a secret key: an allow-list holds the clients' public keys (their PREFIX.pub), never a "
           "PREFIX.key");
    if (l.find("public-key") != std::string_view::npos)
      fail(path, n,
           "'public-key = KEY' is a key file's line: an allow-list has one bare public key per line "
           "(the key line of each client's PREFIX.pub)");
    if (!why.empty()) fail(path, n, quoted(word) + " is not a public key: it " + why);
    AllowedKey a;
    a.key = std::string(word);
    a.line = n;
    if (space != std::string_view::npos) {
      const std::string_view rest = trim(l.substr(space));
      if (!rest.empty() && rest.front() != '#')
        fail(path, n, "after the key, expected nothing or a '#' comment, found " + quoted(rest));
      if (!rest.empty()) a.comment = std::string(trim(rest.substr(1)));
    }
    keys.push_back(std::move(a));
  }
  if (keys.empty())
    fail(path, 0,
         "holds no public key: it would refuse every client (one Z85 public key per line: the key line of "
         "each client's PREFIX.pub)");
  return keys;
}

std::vector<AllowedKey> read_allow_list(const std::string& path) {
  return parse_allow_list(slurp(path, "an allow-list"), path);
}

std::string key_file_text(const std::string& public_key, const std::string& secret_key,
                          const std::string& pub_name) {
  return "# povstream CURVE key pair (ZeroMQ CURVE, Z85), written by `povstream keygen`.\n"
         "# SECRET: keep this file private (mode 0600). Give " +
         pub_name +
         " (the public key alone) to the other side.\n"
         "# A server uses it as `povstream serve --key FILE`, a client as `client_key FILE;` in the povray\n"
         "# block or POVSTREAM_CLIENT_KEY=FILE.\n"
         "public-key = " +
         public_key + "\nsecret-key = " + secret_key + "\n";
}

std::string public_file_text(const std::string& public_key, const std::string& key_name) {
  return public_key + "  # povstream CURVE public key of " + key_name + "\n";
}

}  // namespace povstream::config
