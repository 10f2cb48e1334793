#include <filesystem>
#include <sstream>

#include "commands.hpp"
#include "povstream/config/endpoint.hpp"
#include "povstream/server/render_pool.hpp"

namespace povstream::cli {
namespace fs = std::filesystem;

std::string size_help() {
  const std::string max = std::to_string(server::kMaxImageSide);
  return "image size WIDTHxHEIGHT, each side 1.." + max;
}

std::pair<int, int> parse_size(const std::string& text, const std::string& option) {
  std::istringstream in(text);
  long long w = 0, h = 0;
  char x = 0;
  if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || w <= 0 || h <= 0 || in.peek() != EOF)
    throw CLI::ValidationError(option, "expected WIDTHxHEIGHT (each side 1.." +
                                           std::to_string(server::kMaxImageSide) + "), got '" + text + "'");
  if (w > server::kMaxImageSide || h > server::kMaxImageSide)
    throw CLI::ValidationError(option, text + " is larger than the limit of " +
                                           std::to_string(server::kMaxImageSide) + " pixels per side");
  return {static_cast<int>(w), static_cast<int>(h)};
}

CLI::Validator whole_number(std::function<std::string(long long)> problem, const std::string& description) {
  return CLI::Validator(
      [problem = std::move(problem), description](std::string& s) -> std::string {
        std::size_t used = 0;
        long long v = 0;
        try {
          v = std::stoll(s, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != s.size()) return "must be a whole number " + description + ", got '" + s + "'";
        return problem(v);
      },
      description, "whole_number");
}

CLI::Validator int_range(long long lo, long long hi) {
  const std::string range = std::to_string(lo) + ".." + std::to_string(hi);
  return whole_number(
      [lo, hi, range](long long v) -> std::string {
        if (v < lo || v > hi) return "must be " + range + ", got " + std::to_string(v);
        return "";
      },
      range);
}

CLI::Validator positive_up_to(double hi) {
  std::ostringstream h;
  h << hi;
  const std::string top = h.str();
  return CLI::Validator(
      [hi, top](std::string& s) -> std::string {
        std::size_t used = 0;
        double v = 0;
        try {
          v = std::stod(s, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != s.size() || !(v > 0 && v <= hi))
          return "must be a number > 0 and at most " + top + ", got '" + s + "'";
        return "";
      },
      "0<X<=" + top, "positive_up_to");
}

CLI::Validator endpoint() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const std::string expected =
            "expected tcp://HOST:PORT (PORT 1..65535, or * for any free port) or ipc://PATH (or "
            "tcp:HOST:PORT, ipc:PATH)";
        // tcp:HOST:PORT and ipc:PATH, as a parameter file writes them, mean the same.
        if (const config::Endpoint e = config::normalize_endpoint(s); !e.endpoint.empty()) s = e.endpoint;
        if (s.rfind("ipc://", 0) == 0) return s.size() > 6 ? "" : "'" + s + "' has no path; " + expected;
        if (s.rfind("tcp://", 0) != 0) return "'" + s + "' is not an endpoint: " + expected;
        const auto colon = s.rfind(':');
        const std::string host = s.substr(6, colon > 6 ? colon - 6 : 0), port = s.substr(colon + 1);
        if (colon <= 6 || host.empty() || host.find_first_of(" /") != std::string::npos)
          return "'" + s + "' has no HOST:PORT; " + expected;
        if (port == "*") return "";
        if (port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
            std::stoi(port) < 1 || std::stoi(port) > 65535)
          return "port '" + port + "' of '" + s + "' is not 1..65535 (or * for any free port)";
        return "";
      },
      "ENDPOINT", "endpoint");
}

CLI::Validator not_empty(const std::string& hint) {
  return CLI::Validator(
      [hint](std::string& s) -> std::string { return s.empty() ? "is empty; " + hint : ""; }, "",
      "not_empty");
}

CLI::Validator regular_file() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        std::error_code ec;
        const auto st = fs::status(s, ec);
        if (!fs::exists(st)) return s + " does not exist";
        if (fs::is_directory(st)) return s + " is a directory, not a regular file";
        if (!fs::is_regular_file(st)) return s + " is not a regular file";
        return "";
      },
      "FILE", "regular_file");
}

}  // namespace povstream::cli
