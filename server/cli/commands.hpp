#pragma once
// The subcommands of `povstream`; each registers itself on the CLI11 app and runs when chosen.
#include <CLI/CLI.hpp>
#include <functional>
#include <stdexcept>

namespace povstream::cli {

// A subcommand and what it does when chosen; the action's return value is the exit code.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command add_serve(CLI::App& app);
Command add_render(CLI::App& app);
Command add_movie(CLI::App& app);
Command add_df3(CLI::App& app);
Command add_check(CLI::App& app);
Command add_cells(CLI::App& app);
Command add_mesh(CLI::App& app);
Command add_keygen(CLI::App& app);

// The exit codes of every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;  // the work was started and failed
inline constexpr int kExitUsage = 2;   // bad command line, parameter file or input: nothing was done

// Thrown by an action when the command line does not fit what it finds (a camera DIR does not have):
// reported like a runtime error, with exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The limits the options are checked against (named in --help and in the messages).
inline constexpr int kMaxWorkers = 256;
inline constexpr int kMaxPending = 100000;

// "640x480" -> {640, 480}; each side 1..server::kMaxImageSide.
std::pair<int, int> parse_size(const std::string& text, const std::string& option = "--size");
std::string size_help();

// Validators with messages that say what is wrong and what is expected.
// A whole number (else "must be a whole number DESCRIPTION, got 'X'") for which problem() returns "".
CLI::Validator whole_number(std::function<std::string(long long)> problem, const std::string& description);
CLI::Validator int_range(long long lo, long long hi);  // "must be LO..HI, got X"
CLI::Validator positive_up_to(double hi);              // "must be a number > 0 and at most HI, got X"
CLI::Validator endpoint();  // tcp://HOST:PORT (1..65535 or *), ipc://PATH; rewrites tcp:H:P (->transform)
CLI::Validator not_empty(const std::string& hint);     // "is empty; HINT"
CLI::Validator regular_file();                         // exists and is a file, not a directory

}  // namespace povstream::cli
