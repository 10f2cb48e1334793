#pragma once
// What the K processes of a job wrote of one frame, brought together on process 0, which commits it
// (manifest line, scene files, render jobs) once every process has written its part.
#include <cstdint>
#include <string>
#include <vector>

#include "povstream/server/cluster/comm.hpp"
#include "povstream/server/stage.hpp"

namespace povstream::server::cluster {

// Collective over `c`. On process 0, `w` ends up with every process's files (and `checksums`), bytes, scene
// files and problems after its own, in process order, and `error` with the first process's error; on the
// others they are left as they were. A frame that failed anywhere failed everywhere: each process removes
// its own files (the caller), process 0 counts it lost.
void gather_written(Comm& c, WrittenFrame& w, std::vector<std::uint32_t>& checksums, std::string& error);

}  // namespace povstream::server::cluster
