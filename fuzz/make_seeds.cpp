// Writes the wire-message seeds of the fuzz targets: real Headers serialized as the adaptor sends them,
// each message as the parts a ROUTER reads (routing id, Header, bulk) in the framing of parts.hpp.
//   make_seeds DIR   writes DIR/fuzz_decode/<name> (one message each) and DIR/fuzz_ingest/<name> (whole
//                    sessions: kSessionMark, then messages separated by kMessageSeparator)
// The checked-in fuzz/corpus holds its output; rerun it when the protocol changes.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "parts.hpp"
#include "povstream.pb.h"
#include "povstream/wire/cell_mask.hpp"
#include "run_fixture.hpp"
#include "session.hpp"

namespace fs = std::filesystem;
namespace wire = povstream::wire;
using povstream::fuzz::kDigest;
using povstream::fuzz::kRun;

namespace {

struct Message {
  std::string id;
  wire::Header h;
  std::vector<std::string> bulk;
  std::string bytes() const {
    std::vector<std::string> parts{id, h.SerializeAsString()};
    parts.insert(parts.end(), bulk.begin(), bulk.end());
    return povstream::fuzz::join_parts(parts);
  }
};

wire::Header header(std::uint32_t rank) {
  wire::Header h;
  h.set_version(wire::VERSION_CURRENT);
  h.set_run_id(kRun);
  h.set_rank(rank);
  return h;
}
std::string peer(std::uint32_t rank) {
  return "peer-" + std::to_string(rank);
}

Message hello(std::uint32_t rank, std::uint32_t size, std::uint64_t digest = kDigest, bool resent = false) {
  Message m{peer(rank), header(rank), {}};
  auto* x = m.h.mutable_hello();
  x->set_size(size);
  x->set_host("node-" + std::to_string(rank));
  x->set_pid(4242 + rank);
  x->set_config_digest(digest);
  x->set_resent(resent);
  return m;
}

Message config() {
  Message m{peer(0), header(0), {}};
  auto* c = m.h.mutable_config();
  c->set_parameter_path("fuzz.prm");
  c->set_parameter_text(povstream::fuzz::kParameterText);
  for (int d : povstream::fuzz::kDomain) c->add_domain(d);
  c->set_dx(1.0);
  c->set_config_digest(kDigest);
  return m;
}

void set_box(wire::Payload* p, int xlo, int ylo, int zlo, int xhi, int yhi, int zhi) {
  auto* b = p->mutable_box();
  b->set_xlo(xlo), b->set_ylo(ylo), b->set_zlo(zlo), b->set_xhi(xhi), b->set_yhi(yhi), b->set_zhi(zhi);
}

// A DensField piece: x xlo..xhi of the whole y, z range, float32 or float64.
Message densfield(std::uint32_t rank, std::uint64_t frame, int xlo, int xhi, bool f64 = false) {
  Message m{peer(rank), header(rank), {}};
  auto* p = m.h.mutable_payload();
  p->set_frame(frame);
  p->set_kind(wire::PAYLOAD_KIND_DENSFIELD);
  p->set_item(0);
  p->set_patch(0);
  p->set_encoding(wire::ENCODING_RAW);
  p->set_type(f64 ? wire::VALUE_TYPE_FLOAT64 : wire::VALUE_TYPE_FLOAT32);
  p->set_components(1);
  set_box(p, xlo, 1, 1, xhi, 4, 4);
  const std::size_t n = std::size_t(xhi - xlo + 1) * 16;
  std::string bulk;
  for (std::size_t i = 0; i < n; ++i) {
    if (f64) {
      const double v = 0.5 * double(i % 20);
      bulk.append(reinterpret_cast<const char*>(&v), sizeof v);
    } else {
      const float v = 0.5f * float(i % 20);
      bulk.append(reinterpret_cast<const char*>(&v), sizeof v);
    }
  }
  m.bulk.push_back(bulk);
  return m;
}

// A VectorField piece: samples x xlo..xhi of the whole y, z lattice (2 x 2), 3 components of float64.
Message vectorfield(std::uint32_t rank, std::uint64_t frame, int xlo, int xhi) {
  Message m{peer(rank), header(rank), {}};
  auto* p = m.h.mutable_payload();
  p->set_frame(frame);
  p->set_kind(wire::PAYLOAD_KIND_VECTORFIELD);
  p->set_item(0);
  p->set_patch(0);
  p->set_encoding(wire::ENCODING_RAW);
  p->set_type(wire::VALUE_TYPE_FLOAT64);
  p->set_components(3);
  set_box(p, xlo, 1, 1, xhi, 2, 2);
  std::string bulk;
  for (std::size_t i = 0; i < std::size_t(xhi - xlo + 1) * 4 * 3; ++i) {
    const double v = 0.001 * double(i % 7);
    bulk.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  m.bulk.push_back(bulk);
  return m;
}

// A mask over x xlo..xhi, y ylo..yhi, z 1..4 (CellField `item` flag `sub`, or a Surface part), encoded
// as the adaptor does; `unchanged`: no bytes, the digest of the last whole one.
Message mask(std::uint32_t rank, std::uint64_t frame, wire::PayloadKind kind, std::uint32_t item,
             std::uint32_t sub, int xlo, int xhi, int ylo, int yhi, int seed, bool unchanged = false) {
  Message m{peer(rank), header(rank), {}};
  auto* p = m.h.mutable_payload();
  p->set_frame(frame);
  p->set_kind(kind);
  p->set_item(item);
  p->set_sub(sub);
  p->set_patch(0);
  p->set_type(wire::VALUE_TYPE_UINT8);
  p->set_components(1);
  set_box(p, xlo, ylo, 1, xhi, yhi, 4);
  std::vector<std::uint8_t> cells(std::size_t(xhi - xlo + 1) * std::size_t(yhi - ylo + 1) * 4);
  for (std::size_t i = 0; i < cells.size(); ++i)
    cells[i] = seed == 0 ? (i * 7 + 3) % 5 < 2 : (i > cells.size() / 3);
  std::vector<std::uint8_t> bytes;
  const wire::Encoding e = wire::encode_cell_mask(cells.data(), cells.size(), bytes);
  p->set_encoding(e);
  p->set_digest(wire::cell_mask_digest(e, bytes.data(), bytes.size()));
  p->set_unchanged(unchanged);
  m.bulk.push_back(unchanged ? std::string() : std::string(bytes.begin(), bytes.end()));
  return m;
}

// Records: the Objects stage's or a Surface's band values (float32 x components).
Message records(std::uint32_t rank, std::uint64_t frame, wire::PayloadKind kind, std::uint32_t sub,
                std::uint64_t n, std::uint32_t components, wire::ValueType type) {
  Message m{peer(rank), header(rank), {}};
  auto* p = m.h.mutable_payload();
  p->set_frame(frame);
  p->set_kind(kind);
  p->set_sub(sub);
  p->set_encoding(wire::ENCODING_RAW);
  p->set_type(type);
  p->set_components(components);
  p->set_records(n);
  const std::size_t size = type == wire::VALUE_TYPE_FLOAT64 ? 8 : 4;
  m.bulk.push_back(std::string(n * components * size, '\x01'));
  return m;
}

Message end_of_frame(std::uint32_t rank, std::uint64_t frame, std::uint32_t messages, bool dropped = false,
                     std::uint64_t digest = kDigest) {
  Message m{peer(rank), header(rank), {}};
  auto* e = m.h.mutable_end_of_frame();
  e->set_frame(frame);
  e->set_step(std::int64_t(frame) * 10);
  e->set_messages(messages);
  e->set_dropped(dropped);
  e->set_frames_dropped(dropped ? 1 : 0);
  e->set_config_digest(digest);
  return m;
}

Message bye(std::uint32_t rank, std::uint64_t frames) {
  Message m{peer(rank), header(rank), {}};
  auto* b = m.h.mutable_bye();
  b->set_frames_produced(frames);
  b->set_frames_sent(frames);
  return m;
}

Message heartbeat(std::uint32_t rank) {
  Message m{peer(rank), header(rank), {}};
  m.h.mutable_heartbeat();
  return m;
}

void write(const fs::path& file, const std::string& bytes) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << bytes;
}

std::string session(const std::vector<Message>& messages) {
  std::string out(povstream::fuzz::kSessionMark);
  for (std::size_t i = 0; i < messages.size(); ++i) {
    if (i) out += povstream::fuzz::kMessageSeparator;
    out += messages[i].bytes();
  }
  return out;
}

// Two ranks, each half of the domain in x: frames of a DensField and both CellFields' masks, whole in
// frame 0 and `unchanged` afterwards, as the adaptor sends them.
std::vector<Message> two_ranks(std::uint64_t frames, bool config_late) {
  std::vector<Message> s{hello(0, 2), hello(1, 2)};
  if (!config_late) s.push_back(config());
  for (std::uint64_t f = 0; f < frames; ++f) {
    for (std::uint32_t r = 0; r < 2; ++r) {
      const int xlo = r == 0 ? 1 : 5, xhi = r == 0 ? 4 : 8;
      s.push_back(densfield(r, f, xlo, xhi));
      s.push_back(mask(r, f, wire::PAYLOAD_KIND_CELLFIELD, 0, 0, std::max(xlo, 3), xhi, 1, 4, 0, f > 0));
      s.push_back(mask(r, f, wire::PAYLOAD_KIND_CELLFIELD, 0, 1, std::max(xlo, 3), xhi, 1, 4, 1, f > 0));
      s.push_back(mask(r, f, wire::PAYLOAD_KIND_CELLFIELD, 1, 0, xlo, xhi, 1, 2, 0, f > 0));
      s.push_back(heartbeat(r));
      s.push_back(end_of_frame(r, f, 4));
    }
    if (config_late && f == frames - 1) s.push_back(config());
  }
  s.push_back(bye(0, frames));
  s.push_back(bye(1, frames));
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_seeds DIR\n";
    return 2;
  }
  const fs::path dir = argv[1];
  const fs::path d = dir / "fuzz_decode", g = dir / "fuzz_ingest";
  const std::vector<std::pair<std::string, Message>> one = {
      {"hello", hello(0, 2)},
      {"hello-resent", hello(1, 2, kDigest, true)},
      {"config", config()},
      {"densfield-float32", densfield(0, 3, 1, 4)},
      {"densfield-float64", densfield(1, 3, 5, 8, true)},
      {"cellfield-mask", mask(0, 3, wire::PAYLOAD_KIND_CELLFIELD, 0, 1, 3, 8, 1, 4, 0)},
      {"cellfield-runs", mask(0, 3, wire::PAYLOAD_KIND_CELLFIELD, 1, 0, 1, 8, 1, 2, 1)},
      {"cellfield-unchanged", mask(1, 4, wire::PAYLOAD_KIND_CELLFIELD, 0, 0, 5, 8, 1, 4, 0, true)},
      {"surface-liquid", mask(0, 3, wire::PAYLOAD_KIND_SURFACE, 0, wire::SURFACE_PART_LIQUID, 1, 8, 1, 4, 1)},
      {"surface-band", mask(0, 3, wire::PAYLOAD_KIND_SURFACE, 0, wire::SURFACE_PART_BAND, 1, 8, 1, 4, 0)},
      {"surface-values",
       records(0, 3, wire::PAYLOAD_KIND_SURFACE, wire::SURFACE_PART_VALUES, 12, 1, wire::VALUE_TYPE_FLOAT32)},
      {"surface-normals",
       records(0, 3, wire::PAYLOAD_KIND_SURFACE, wire::SURFACE_PART_NORMALS, 5, 3, wire::VALUE_TYPE_FLOAT32)},
      {"objects", records(0, 3, wire::PAYLOAD_KIND_OBJECTS, 0, 3, 8, wire::VALUE_TYPE_FLOAT64)},
      {"vectorfield", vectorfield(0, 3, 1, 4)},
      {"end-of-frame", end_of_frame(0, 3, 5)},
      {"end-of-frame-dropped", end_of_frame(1, 3, 0, true)},
      {"bye", bye(1, 10)},
      {"heartbeat", heartbeat(0)},
  };
  for (const auto& [name, m] : one) write(d / name, m.bytes());

  write(g / "two-ranks", session(two_ranks(3, false)));
  write(g / "two-ranks-config-late", session(two_ranks(2, true)));
  std::vector<Message> s{hello(0, 2),
                         hello(1, 2, 0x666),
                         config(),
                         densfield(0, 0, 1, 4),
                         densfield(1, 0, 5, 8),
                         end_of_frame(0, 0, 1),
                         end_of_frame(1, 0, 1),
                         bye(0, 1),
                         bye(1, 1)};
  write(g / "rank-of-another-configuration", session(s));
  s = {hello(0, 1),
       config(),
       densfield(0, 0, 1, 8),
       end_of_frame(0, 0, 1),
       end_of_frame(0, 1, 0, true),
       records(0, 2, wire::PAYLOAD_KIND_OBJECTS, 0, 2, 8, wire::VALUE_TYPE_FLOAT64),
       mask(0, 2, wire::PAYLOAD_KIND_SURFACE, 0, wire::SURFACE_PART_LIQUID, 1, 8, 1, 4, 1),
       records(0, 2, wire::PAYLOAD_KIND_SURFACE, wire::SURFACE_PART_VALUES, 4, 1, wire::VALUE_TYPE_FLOAT32),
       end_of_frame(0, 2, 3),
       hello(0, 1, kDigest, true),
       densfield(0, 3, 1, 8),
       end_of_frame(0, 3, 1),
       bye(0, 4)};
  write(g / "one-rank-every-kind-and-a-re-hello", session(s));
  std::cout << "make_seeds: " << one.size() << " messages in " << d.string() << ", 4 sessions in "
            << g.string() << "\n";
  return 0;
}
