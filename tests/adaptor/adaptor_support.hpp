#pragma once
// What the adaptor's tests against a real ZeroMQ peer share (adaptor_test: the public API, without MPI
// but for the C API's communicator): the small run they open, its fields and flag fields, and reading the
// messages a FakeServer recorded.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "povstream.pb.h"
#include "povstream/adaptor.hpp"
#include "povstream/test/fake_server.hpp"
#include "povstream/test/temp_dir.hpp"

namespace povstream::adaptor::test {

using povstream::test::FakeServer;
using povstream::test::TempDir;

// A port nobody listens on: bound by the OS, then released.
std::string unused_endpoint();

// An 8x6x4 domain with two DensFields (a slice of FIELD_VELOCITY, the whole FIELD_DENS), a camera and two
// resources (extra.inc is written into `dir`); the queue as given.
std::unique_ptr<povstream::Adaptor> open_adaptor(const TempDir& dir, const std::string& endpoint,
                                                 double queue_mb = 64, const std::string& policy = "drop");

// A whole-domain velocity field, one ghost layer, SoA (x fastest, then component planes).
struct Velocity {
  static constexpr int g = 1, nx = 8 + 2, ny = 6 + 2, nz = 4 + 2;
  std::vector<double> v = std::vector<double>(3 * nx * ny * nz);
  double& at(int c, int i, int j, int k) {
    return v[((c * nz + (k + g - 1)) * ny + (j + g - 1)) * nx + (i + g - 1)];
  }
  povstream_patch patch() {
    const int lo[3] = {1, 1, 1}, hi[3] = {8, 6, 4};
    povstream_patch p;
    povstream_patch_contiguous(&p, lo, hi, g, v.data(), POVSTREAM_FLOAT64, 3, 0);
    return p;
  }
};

// u = (0.1 i, 0.01 j, 0.001 k) in cell (i, j, k).
Velocity moving_velocity();

povstream::wire::Header header_of(const std::string& m);

// The lines of `text` that contain `what`.
std::vector<std::string> lines_with(const std::string& text, const std::string& what);

// The C API takes an MPI communicator: MPI is started for the tests that use it, as a singleton (no
// mpiexec), and finished at exit.
MPI_Comm mpi_world();

// A sphere of radius 0.5 at (x, y, z) of vis type 1, moving and pushed.
povstream_object sphere(std::uint64_t id, double x, double y, double z);

// --- CellFields --------------------------------------------------------------------------------------------

// Two CellFields on the 8x6x4 domain: FLAG_FIELD in x 2..7 with flags NOSLIP, 768 (wireframe) and 512;
// OTHER in z 3..4 with flag 1.
extern const char* const kCellPrm;

// A run of the parameter file `text`, written as cells.prm.
std::unique_ptr<povstream::Adaptor> open_cells(const TempDir& dir, const std::string& endpoint,
                                               const char* text = kCellPrm);

// A whole-domain flag field of T with one ghost layer; `stride` elements between cells in x (an
// array of structures of `stride` members, the flags being the first).
template <class T>
struct Flags {
  static constexpr int g = 1, nx = 8 + 2, ny = 6 + 2, nz = 4 + 2;
  int stride = 1;
  std::vector<T> f;
  explicit Flags(int s = 1) : stride(s), f(std::size_t(s) * nx * ny * nz, T(0x7f)) {}  // ghosts: garbage
  T& at(int i, int j, int k) {
    return f[std::size_t(stride) * (((k + g - 1) * ny + (j + g - 1)) * nx + (i + g - 1))];
  }
  povstream_patch patch(povstream_value_type type) {
    const int lo[3] = {1, 1, 1}, hi[3] = {8, 6, 4};
    povstream_patch p;
    povstream_patch_contiguous(&p, lo, hi, g, f.data(), type, 1, 1);
    p.stride_x = stride;
    p.stride_y = std::int64_t(stride) * nx;
    p.stride_z = std::int64_t(stride) * nx * ny;
    return p;
  }
};

// Solid cells where (i + 2j + 3k) % 5 == 0, moving-wall bits on y = 6, fluid elsewhere.
template <class T>
Flags<T> channel_flags(int stride = 1) {
  Flags<T> fl(stride);
  for (int k = 1; k <= 4; ++k)
    for (int j = 1; j <= 6; ++j)
      for (int i = 1; i <= 8; ++i)
        fl.at(i, j, k) = T(((i + 2 * j + 3 * k) % 5 == 0 ? 256 : 1) | (j == 6 ? 512 : 0));
  return fl;
}

// The expected mask of a flag value over a box, x fastest.
template <class T>
std::vector<std::uint8_t> expected_mask(Flags<T>& fl, std::uint32_t value, const int lo[3], const int hi[3]) {
  std::vector<std::uint8_t> m;
  for (int k = lo[2]; k <= hi[2]; ++k)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int i = lo[0]; i <= hi[0]; ++i) m.push_back((std::uint32_t(fl.at(i, j, k)) & value) == value);
  return m;
}

struct CellPayload {
  povstream::wire::Payload p;
  std::string bulk;
  std::vector<std::uint8_t> mask() const;  // decoded
};

// The CellField payloads among `msgs`, in order.
std::vector<CellPayload> cell_payloads(const std::vector<std::vector<std::string>>& msgs);

// --- A server that goes, comes back or sends the rank elsewhere (resync_test, redirect_test)
// ----------------

// A run on the 8x6x4 domain with the whole FIELD_DENS and a CellField of one flag, the given heartbeat and
// server_timeout (seconds), close_timeout 5; one rank of `comm` (a SerialComm when null).
std::unique_ptr<povstream::Adaptor> open_resync(const TempDir& dir, const std::string& endpoint,
                                                double heartbeat = 1, double timeout = 5,
                                                std::unique_ptr<povstream::adaptor::Comm> comm = nullptr);

// One frame of that run: densities and the static flags.
void put_frame(povstream::Adaptor& a, std::int64_t step, Flags<std::uint16_t>& fl);

// What a server heard from a rank (from every rank when `rank` is negative), message by message:
// "hello", "hello again before N", "config", "dens N", "mask N whole" / "mask N unchanged", "end N",
// "bye", "heartbeat".
std::vector<std::string> story(const std::vector<std::vector<std::string>>& msgs, int rank = -1);
std::vector<std::string> without_heartbeats(std::vector<std::string> s);

}  // namespace povstream::adaptor::test
