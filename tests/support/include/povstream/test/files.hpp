#pragma once
// Reading what the code under test wrote.
#include <filesystem>
#include <string>

namespace povstream::test {

// The file's bytes; empty when it is missing or cannot be read (the tests compare against what they expect).
std::string slurp(const std::filesystem::path& path);

}  // namespace povstream::test
