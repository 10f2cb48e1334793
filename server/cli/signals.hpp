#pragma once
// SIGINT and SIGTERM for the long-running subcommands (serve, render): the first asks for a clean stop,
// the second ends the process at once.
#include <atomic>
#include <string>

namespace povstream::cli {

// After this, the first SIGINT/SIGTERM sets the returned flag and prints `first` on stderr, prefixed by
// the signal's name; a second one kills the running povray/ffmpeg children and exits with 128 + signal
// (130 for SIGINT, 143 for SIGTERM) without writing anything more.
const std::atomic<bool>& stop_on_signals(const std::string& first);

// The signal that set the flag (SIGINT or SIGTERM), 0 if none came.
int stop_signal();

}  // namespace povstream::cli
