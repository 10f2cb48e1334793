#pragma once
// Helpers shared by the config tests.
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "povstream/config/povray_config.hpp"

namespace povstream::config::test {

// Runs f and returns the ConfigError it throws; a test failure if it throws nothing.
inline ConfigError error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a ConfigError";
  return ConfigError({"<none>", 0, 0}, "<no error>");
}

inline ConfigError parse_error(const std::string& text, const std::string& path = "t.prm") {
  return error_of([&] { ParameterFile::parse(text, path); });
}

inline Domain cube(int n, double dx = 1.0) {
  Domain d;
  d.cells = {n, n, n};
  d.dx = dx;
  return d;
}

inline PovrayConfig load(const std::string& text, const Domain& d = cube(50)) {
  return load_povray(ParameterFile::parse(text, "t.prm"), d);
}

inline ConfigError load_error(const std::string& text, const Domain& d = cube(50)) {
  return error_of([&] { load(text, d); });
}

// "line:column", to compare places compactly.
inline std::string at(const SourceLocation& w) {
  return std::to_string(w.line) + ":" + std::to_string(w.column);
}
inline std::string at(const ConfigError& e) {
  return at(e.where());
}

}  // namespace povstream::config::test
