#pragma once
// ZeroMQ CURVE keys as povstream keeps them on disk (written by `povstream keygen`, read by `serve --key`,
// `serve --allow` and the adaptor's `client_key`). Z85 text (ZeroMQ RFC 32): a 32-byte key is 40
// characters. Parsing only: making keys and deriving a public key from a secret one need libzmq, which
// the callers link (this library is standard C++ only).
//
// A key file (PREFIX.key, mode 0600):
//   # comments and blank lines
//   public-key = <40 characters of Z85>
//   secret-key = <40 characters of Z85>
// A public-key file (PREFIX.pub) and an allow-list (one client per line) are the same format: the first
// word of a line is a Z85 public key, whatever follows it after white space must start with '#'
// (a comment: whose key it is); lines starting with '#' are comments (no Z85 key starts with '#'). So `cat alice.pub bob.pub >
// clients.allow` makes an allow-list.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace povstream::config {

inline constexpr std::size_t kZ85KeyChars = 40;  // a 32-byte CURVE key in Z85

// "FILE:LINE: cause" (LINE omitted when the file as a whole is at fault).
class KeyFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Empty if `text` is a Z85-encoded 32-byte key, else why not ("is 39 characters, ...").
std::string z85_key_problem(std::string_view text);
// The 32 bytes of a key that passed z85_key_problem.
std::vector<std::uint8_t> z85_decode_key(std::string_view text);

struct KeyFile {
  std::string path;
  std::string public_key;             // Z85; empty if the file has no public-key line
  std::string secret_key;             // Z85
  int public_line = 0;                // where public_key was read (for "does not match" messages)
  std::vector<std::string> warnings;  // e.g. readable by others
};

// Reads a key file (PREFIX.key). Throws KeyFileError naming the file and line.
KeyFile read_key_file(const std::string& path);
KeyFile parse_key_file(const std::string& text, const std::string& path);

struct AllowedKey {
  std::string key;      // Z85
  std::string comment;  // what follows '#' on its line, trimmed
  int line = 0;
};

// Reads an allow-list (or a PREFIX.pub). Throws KeyFileError naming the file and line; an empty list is
// an error (it would refuse every client).
std::vector<AllowedKey> read_allow_list(const std::string& path);
std::vector<AllowedKey> parse_allow_list(const std::string& text, const std::string& path);

// The texts `povstream keygen` writes.
std::string key_file_text(const std::string& public_key, const std::string& secret_key,
                          const std::string& pub_name);
std::string public_file_text(const std::string& public_key, const std::string& key_name);

}  // namespace povstream::config
