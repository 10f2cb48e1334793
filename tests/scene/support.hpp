#pragma once
// Helpers of the scene tests: temporary directories, files, SDL tokens, PPM images, running POV-Ray.
#include <cstdint>
#include <string>
#include <vector>

#include "povstream/test/temp_dir.hpp"

namespace povstream::scene::test {

// The tests' own fixtures, in tests/scene/fixtures (always there).
std::string fixture_path(const std::string& name);
std::string fixture(const std::string& name);  // its text

// The report's listings in POVSTREAM_SHARED_DIR/seed/listings: optional, only next to a checkout that has
// them. The conformance tests against them skip when seed_listings_missing() gives a reason.
std::string shared_dir();                           // POVSTREAM_SHARED_DIR
std::string seed_listings_missing();                // "" if the listings are there, else why not
std::string seed_listing(const std::string& name);  // text of shared/seed/listings/<name>

// A fresh directory under the system temp dir, removed with its contents at destruction
// (kept if POVSTREAM_KEEP_TMP is set, for inspection): the test-support library's.
using povstream::test::TempDir;

std::string read_bytes(const std::string& path);
void write_bytes(const std::string& path, const std::string& bytes);  // creates parent directories
std::vector<std::string> list_files(const std::string& dir);          // names in dir, sorted

// POV-Ray SDL tokens with comments and whitespace removed: directives (#declare) are one token, strings
// ("...") are one token, numbers and identifiers are one token each, any other character is one token.
std::vector<std::string> sdl_tokens(const std::string& text);
std::string join(const std::vector<std::string>& tokens);
// Token-wise containment of `part` in `text` (whitespace and comments do not matter).
bool contains_tokens(const std::string& text, const std::string& part);
// Replaces the single occurrence of `from` in tokens by `to`; returns false (and leaves tokens) unless
// `from` occurs exactly once.
bool replace_once(std::vector<std::string>& tokens, const std::vector<std::string>& from,
                  const std::vector<std::string>& to);

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // 8 bits per channel, rows top to bottom
  struct Pixel {
    double r, g, b;
  };
  // Mean colour of the (2r+1)^2 pixels around (col,row), clipped to the image.
  Pixel mean(int col, int row, int r = 1) const;
};
Image read_ppm(const std::string& path);  // P6, maxval up to 65535

struct PovrayRun {
  int exit_code = -1;
  std::string log;  // stdout and stderr
};
// Runs POVRAY_EXECUTABLE in dir with the arguments (e.g. "+ICam0.pov"), display off.
PovrayRun run_povray(const std::string& dir, const std::string& args);

}  // namespace povstream::scene::test
