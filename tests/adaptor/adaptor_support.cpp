#include "adaptor_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <zmq.hpp>

#include "povstream/wire/cell_mask.hpp"

namespace povstream::adaptor::test {

std::string unused_endpoint() {
  zmq::context_t ctx;
  zmq::socket_t s(ctx, zmq::socket_type::pull);
  s.bind("tcp://127.0.0.1:*");
  std::string ep = s.get(zmq::sockopt::last_endpoint);
  s.close();
  return ep;
}

namespace {

const char* kPrm = R"(
lbm { domain <8,6,4>; }
povray {
  spacing 5;
  queue_mb %QUEUE%;
  queue %POLICY%;
  block_timeout 0.2;
  close_timeout 5;
  DensField { x L 3..6; y L 0..'domainY'; z L 2..2; field FIELD_VELOCITY; range 0..1; precision 1; }
  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 0..'domainZ'; field FIELD_DENS; range 0.9..1.1; precision 2; }
  camera { position L <4,3,20>; lookAt L <4,3,2>; }
  resource { file "textures.inc"; }
  resource { file extra.inc; }
}
)";

std::string prm(double queue_mb, const std::string& policy) {
  std::string s = kPrm;
  s.replace(s.find("%QUEUE%"), 7, std::to_string(queue_mb));
  s.replace(s.find("%POLICY%"), 8, policy);
  return s;
}

}  // namespace

std::unique_ptr<povstream::Adaptor> open_adaptor(const TempDir& dir, const std::string& endpoint,
                                                 double queue_mb, const std::string& policy) {
  dir.file("extra.inc", "#declare Extra = 1;\n");
  povstream::AdaptorOptions o;
  o.parameter_file = dir.file("run.prm", prm(queue_mb, policy));
  o.domain = {8, 6, 4};
  o.endpoint = endpoint;
  return povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
}

Velocity moving_velocity() {
  Velocity u;
  for (int k = 1; k <= 4; ++k)
    for (int j = 1; j <= 6; ++j)
      for (int i = 1; i <= 8; ++i) {
        u.at(0, i, j, k) = 0.1 * i;
        u.at(1, i, j, k) = 0.01 * j;
        u.at(2, i, j, k) = 0.001 * k;
      }
  return u;
}

povstream::wire::Header header_of(const std::string& m) {
  povstream::wire::Header h;
  EXPECT_TRUE(h.ParseFromString(m));
  return h;
}

std::vector<std::string> lines_with(const std::string& text, const std::string& what) {
  std::vector<std::string> out;
  std::size_t b = 0;
  while (b < text.size()) {
    std::size_t e = text.find('\n', b);
    if (e == std::string::npos) e = text.size();
    const std::string line = text.substr(b, e - b);
    if (line.find(what) != std::string::npos) out.push_back(line);
    b = e + 1;
  }
  return out;
}

MPI_Comm mpi_world() {
  int up = 0;
  MPI_Initialized(&up);
  if (!up) {
    MPI_Init(nullptr, nullptr);
    std::atexit([] { MPI_Finalize(); });
  }
  return MPI_COMM_WORLD;
}

povstream_object sphere(std::uint64_t id, double x, double y, double z) {
  povstream_object o{};
  o.id = id;
  o.shape = POVSTREAM_SPHERE;
  o.vis_type = 1;
  o.size[0] = 0.5;
  o.position[0] = x, o.position[1] = y, o.position[2] = z;
  o.rotation[0] = 1.0;
  o.velocity[0] = 0.25;
  o.angular_velocity[2] = 0.125;
  o.force[0] = 1.0, o.force[1] = -2.0, o.force[2] = 3.0;
  return o;
}

namespace {

const char* kResyncPrm = R"(
lbm { domain <8,6,4>; }
povray {
  close_timeout 5;
  heartbeat %HEARTBEAT%;
  server_timeout %TIMEOUT%;
  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 0..'domainZ'; field FIELD_DENS; range 0.9..1.1; precision 2; }
  CellField { x L 2..7; flag { value 256; } }
}
)";

}  // namespace

std::unique_ptr<povstream::Adaptor> open_resync(const TempDir& dir, const std::string& endpoint,
                                                double heartbeat, double timeout,
                                                std::unique_ptr<povstream::adaptor::Comm> comm) {
  std::string text = kResyncPrm;
  text.replace(text.find("%HEARTBEAT%"), 11, std::to_string(heartbeat));
  text.replace(text.find("%TIMEOUT%"), 9, std::to_string(timeout));
  povstream::AdaptorOptions o;
  o.parameter_file = dir.file("resync.prm", text);
  o.domain = {8, 6, 4};
  o.endpoint = endpoint;
  if (!comm) comm = std::make_unique<povstream::adaptor::SerialComm>();
  return povstream::Adaptor::open(o, std::move(comm));
}

void put_frame(povstream::Adaptor& a, std::int64_t step, Flags<std::uint16_t>& fl) {
  static std::vector<float> dens(10 * 8 * 6, 1.0f);
  const int lo[3] = {1, 1, 1}, hi[3] = {8, 6, 4};
  povstream_patch d;
  povstream_patch_contiguous(&d, lo, hi, 1, dens.data(), POVSTREAM_FLOAT32, 1, 0);
  ASSERT_TRUE(a.begin_frame(step));
  a.put_field("FIELD_DENS", d);
  a.put_flags("FLAG_FIELD", fl.patch(POVSTREAM_UINT16));
  a.end_frame();
}

std::vector<std::string> story(const std::vector<std::vector<std::string>>& msgs, int rank) {
  std::vector<std::string> out;
  for (const auto& m : msgs) {
    const auto h = header_of(m[0]);
    if (rank >= 0 && h.rank() != static_cast<std::uint32_t>(rank)) continue;
    if (h.has_hello())
      out.push_back(h.hello().resent() ? "hello again before " + std::to_string(h.hello().next_frame())
                                       : "hello");
    else if (h.has_config())
      out.push_back("config");
    else if (h.has_payload() && h.payload().kind() == povstream::wire::PAYLOAD_KIND_CELLFIELD)
      out.push_back("mask " + std::to_string(h.payload().frame()) +
                    (h.payload().unchanged() ? " unchanged" : " whole"));
    else if (h.has_payload())
      out.push_back("dens " + std::to_string(h.payload().frame()));
    else if (h.has_end_of_frame())
      out.push_back("end " + std::to_string(h.end_of_frame().frame()));
    else if (h.has_bye())
      out.push_back("bye");
    else if (h.has_heartbeat())
      out.push_back("heartbeat");
  }
  return out;
}

std::vector<std::string> without_heartbeats(std::vector<std::string> s) {
  s.erase(std::remove(s.begin(), s.end(), "heartbeat"), s.end());
  return s;
}

const char* const kCellPrm = R"(
lbm { domain <8,6,4>; }
povray {
  close_timeout 5;
  CellField { x L 2..7; flag { value NOSLIP; } flag { value 768; wireframe; } flag { value 512; } }
  CellField { field OTHER; z L 3..4; flag { value 1; } }
}
)";

std::unique_ptr<povstream::Adaptor> open_cells(const TempDir& dir, const std::string& endpoint,
                                               const char* text) {
  povstream::AdaptorOptions o;
  o.parameter_file = dir.file("cells.prm", text);
  o.domain = {8, 6, 4};
  o.endpoint = endpoint;
  return povstream::Adaptor::open(o, std::make_unique<povstream::adaptor::SerialComm>());
}

std::vector<std::uint8_t> CellPayload::mask() const {
  const auto& b = p.box();
  const std::size_t n =
      std::size_t(b.xhi() - b.xlo() + 1) * (b.yhi() - b.ylo() + 1) * (b.zhi() - b.zlo() + 1);
  std::vector<std::uint8_t> m(n);
  povstream::wire::decode_cell_mask(p.encoding(), reinterpret_cast<const std::uint8_t*>(bulk.data()),
                                    bulk.size(), n, m.data());
  return m;
}

std::vector<CellPayload> cell_payloads(const std::vector<std::vector<std::string>>& msgs) {
  std::vector<CellPayload> out;
  for (const auto& m : msgs) {
    const auto h = header_of(m[0]);
    if (!h.has_payload() || h.payload().kind() != povstream::wire::PAYLOAD_KIND_CELLFIELD) continue;
    EXPECT_EQ(m.size(), 2u) << "a CellField payload has one bulk part, empty when unchanged";
    out.push_back({h.payload(), m.size() > 1 ? m[1] : ""});
  }
  return out;
}

}  // namespace povstream::adaptor::test
