// A hostile client (tests/e2e/hostile_barrage.sh): a DEALER that sends the server every kind of malformed
// message — garbage, truncated headers, wrong versions, absurd hellos, hello floods of random runs, configs
// with absurd domains and sizes, payloads with unknown enums, absurd counts and declared sizes, boxes
// outside the domain of every kind, bad masks, a mask flood, end-of-frames that do not add up, a part
// beyond ZMQ_MAXMSGSIZE — and frames of NaN, infinities and absurd objects, then (with --own-frames) valid
// frames of its own run, whose Acks it waits for: the server must still serve it.
//
//   hostile_client ENDPOINT [--good-run HEX --good-ranks N] [--own-frames K] [--until FILE]
//                  [--round-done FILE] [--big]
// --until repeats the barrage until FILE exists; --round-done creates FILE after each round.
// Prints "malformed inputs tried: N" and one line per class. Exit 0, or 1 if --own-frames were not acked.
#include <sys/stat.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "povstream.pb.h"
#include "povstream/test/wire_messages.hpp"
#include "povstream/wire/cell_mask.hpp"
#include "povstream/wire/object_record.hpp"

namespace wire = povstream::wire;
namespace rec = povstream::wire::object_record;

namespace {

constexpr std::uint64_t kDigest = 0x4057113;
constexpr std::array<int, 3> kDomain{8, 6, 4};
constexpr int kCells = 8 * 6 * 4;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// `filename` climbs out of the output directory: the run must still write below it.
const char* kPrm = R"(
povray {
  filename ../../../hostile-escape;
  PovVisType { id 1; texture pigment{ rgb <0.1,0.2,1> }; track; force; }
  DensField { field FIELD_DENS; range 0..1; }
  CellField { flag { value 256; } }
  camera { position L <4,20,2>; lookAt L <4,3,2>; pointlight { position L <4,20,2>; } }
}
freesurface { smoothsurface 0.5; }
)";

using Record = povstream::test::ObjectRecord;
constexpr auto sphere = povstream::test::sphere_record;

template <class T>
std::string bytes_of(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

class Client {
 public:
  Client(const std::string& endpoint, std::uint64_t run) : s_(ctx_, zmq::socket_type::dealer), run_(run) {
    s_.set(zmq::sockopt::linger, 10000);
    s_.set(zmq::sockopt::sndhwm, 0);  // never drop: every input is tried
    s_.connect(endpoint);
  }

  wire::Header header(std::uint32_t rank = 0, std::uint64_t run = 0) const {
    return povstream::test::header_of_run(run ? run : run_, rank);
  }

  // One malformed input of class `what` (counted), or a valid message (what = nullptr).
  void raw(const std::vector<std::string>& parts, const char* what) {
    for (std::size_t i = 0; i < parts.size(); ++i)
      s_.send(zmq::buffer(parts[i]), i + 1 < parts.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    if (what) ++tried_[what];
  }
  void send(const wire::Header& h, const char* what) { raw({h.SerializeAsString()}, what); }
  void send(const wire::Header& h, const std::string& bulk, const char* what) {
    raw({h.SerializeAsString(), bulk}, what);
  }

  // A payload of the own run: kind, box (gridded) or records, and the bulk.
  wire::Header payload(std::uint64_t frame, wire::PayloadKind kind, wire::ValueType type, std::uint32_t comps,
                       std::uint32_t sub = 0, std::uint32_t patch = 0) const {
    auto h = header();
    auto* p = h.mutable_payload();
    p->set_frame(frame);
    p->set_kind(kind);
    p->set_type(type);
    p->set_components(comps);
    p->set_sub(sub);
    p->set_patch(patch);
    p->set_encoding(wire::ENCODING_RAW);
    return h;
  }
  static void box(wire::Header& h, std::array<int, 3> lo, std::array<int, 3> hi) {
    povstream::test::set_box(*h.mutable_payload(), lo, hi);
  }
  static void mask(wire::Header& h, const std::vector<std::uint8_t>& m, std::string* bulk) {
    std::vector<std::uint8_t> enc;
    const wire::Encoding e = wire::encode_cell_mask(m.data(), m.size(), enc);
    h.mutable_payload()->set_encoding(e);
    h.mutable_payload()->set_type(wire::VALUE_TYPE_UINT8);
    h.mutable_payload()->set_components(1);
    h.mutable_payload()->set_digest(wire::cell_mask_digest(e, enc.data(), enc.size()));
    *bulk = bytes_of(enc);
  }
  void end(std::uint64_t frame, std::uint32_t messages, const char* what = nullptr, bool dropped = false,
           std::uint64_t digest = kDigest) {
    auto h = header();
    auto* e = h.mutable_end_of_frame();
    e->set_frame(frame);
    e->set_step(std::int64_t(frame) * 10);
    e->set_messages(messages);
    e->set_dropped(dropped);
    e->set_config_digest(digest);
    send(h, what);
  }

  // A whole frame of the own run (DensField, CellField, Objects, Surface): values as given.
  void frame(std::uint64_t f, const std::vector<double>& dens, const std::vector<Record>& objects,
             const std::vector<float>& fill, const std::vector<float>& normals) {
    auto d = payload(f, wire::PAYLOAD_KIND_DENSFIELD, wire::VALUE_TYPE_FLOAT64, 1);
    box(d, {1, 1, 1}, kDomain);
    send(d, bytes_of(dens), nullptr);
    std::vector<std::uint8_t> walls(kCells, 0);
    for (int i = 0; i < kCells; ++i) walls[std::size_t(i)] = i % 8 == 0;
    auto c = payload(f, wire::PAYLOAD_KIND_CELLFIELD, wire::VALUE_TYPE_UINT8, 1);
    box(c, {1, 1, 1}, kDomain);
    std::string bulk;
    mask(c, walls, &bulk);
    send(c, bulk, nullptr);
    auto o = payload(f, wire::PAYLOAD_KIND_OBJECTS, wire::VALUE_TYPE_FLOAT64, rec::kDoubles);
    o.mutable_payload()->set_records(objects.size());
    send(o, bytes_of(objects), nullptr);
    std::vector<std::uint8_t> liquid(kCells), band(kCells, 1);
    for (int i = 0; i < kCells; ++i) liquid[std::size_t(i)] = fill[std::size_t(i)] > 0.5f;
    int n = 3;
    for (auto [part, m] : {std::pair{wire::SURFACE_PART_LIQUID, &liquid},
                           {wire::SURFACE_PART_BAND, &band},
                           {wire::SURFACE_PART_NORMAL_BAND, &band}}) {
      auto s = payload(f, wire::PAYLOAD_KIND_SURFACE, wire::VALUE_TYPE_UINT8, 1, std::uint32_t(part));
      box(s, {1, 1, 1}, kDomain);
      mask(s, *m, &bulk);
      send(s, bulk, nullptr);
      ++n;
    }
    auto v = payload(f, wire::PAYLOAD_KIND_SURFACE, wire::VALUE_TYPE_FLOAT32, 1, wire::SURFACE_PART_VALUES);
    v.mutable_payload()->set_records(kCells);
    send(v, bytes_of(fill), nullptr);
    auto nv = payload(f, wire::PAYLOAD_KIND_SURFACE, wire::VALUE_TYPE_FLOAT32, 3, wire::SURFACE_PART_NORMALS);
    nv.mutable_payload()->set_records(kCells);
    send(nv, bytes_of(normals), nullptr);
    end(f, std::uint32_t(n + 2));
  }

  // The newest Ack within `limit`.
  bool acked(std::uint64_t frames, std::uint64_t last, std::chrono::seconds limit) {
    const auto until = std::chrono::steady_clock::now() + limit;
    while (const auto a = next_ack(until)) {
      const wire::Header& h = *a;
      std::printf("ack: %llu frames received, last %llu\n", (unsigned long long)h.ack().frames_received(),
                  (unsigned long long)h.ack().last_frame());
      if (h.ack().frames_received() >= frames && h.ack().last_frame() == last) return true;
    }
    return false;
  }

  // A run of one rank that only says Hello, first of all (the Hellos of made-up runs that come later may
  // fill the server's places for runs). Saying its Hello again later and getting the answer tells that the
  // server has read everything sent on this connection before it: the server reads a connection in order
  // and answers every Hello. Both wait within `limit`.
  bool open_sentinel(std::uint64_t run, std::chrono::seconds limit) {
    sentinel_ = run;
    return say_sentinel_hello(limit);
  }
  bool read_by_server(std::chrono::seconds limit) { return say_sentinel_hello(limit); }

  std::map<std::string, std::uint64_t>& tried() { return tried_; }
  zmq::context_t& context() { return ctx_; }

 private:
  zmq::context_t ctx_{1};
  zmq::socket_t s_;
  std::uint64_t run_;
  std::map<std::string, std::uint64_t> tried_;
  std::uint64_t sentinel_ = 0;

  bool say_sentinel_hello(std::chrono::seconds limit) {
    auto h = header(0, sentinel_);
    h.mutable_hello()->set_size(1);
    h.mutable_hello()->set_host("hostile sentinel");
    h.mutable_hello()->set_config_digest(kDigest);
    send(h, nullptr);
    const auto until = std::chrono::steady_clock::now() + limit;
    while (const auto a = next_ack(until))
      if (a->run_id() == sentinel_) return true;
    return false;
  }

  // The next Ack from the server before `until`, or nothing.
  std::optional<wire::Header> next_ack(std::chrono::steady_clock::time_point until) {
    while (std::chrono::steady_clock::now() < until) {
      zmq::pollitem_t item{s_.handle(), 0, ZMQ_POLLIN, 0};
      if (zmq::poll(&item, 1, std::chrono::milliseconds(200)) <= 0) continue;
      zmq::message_t m;
      if (!s_.recv(m, zmq::recv_flags::dontwait)) continue;
      wire::Header h;
      if (h.ParseFromArray(m.data(), int(m.size())) && h.has_ack()) return h;
    }
    return std::nullopt;
  }
};

std::vector<float> surface_fill() {
  std::vector<float> fill(kCells);
  for (int i = 0; i < kCells; ++i) fill[std::size_t(i)] = i % 8 < 4 ? 1.f : 0.f;
  return fill;
}
std::vector<float> surface_normals() {
  std::vector<float> n(3 * kCells, 0.f);
  for (int i = 0; i < kCells; ++i) n[3 * std::size_t(i)] = 1.f;
  return n;
}

// Everything that fails before a run is known, or at the run/rank gate.
void stateless(Client& c, std::mt19937_64& rng, std::uint64_t good_run, std::uint32_t good_ranks) {
  std::uniform_int_distribution<int> byte(0, 255), len(0, 200);
  for (int i = 0; i < 50; ++i) {
    std::string g(std::size_t(len(rng)), '\0');
    for (char& ch : g) ch = char(byte(rng));
    if (i % 2)
      c.raw({g}, "garbage");
    else
      c.raw({g, g, g}, "garbage");
  }
  c.raw({""}, "garbage");
  auto h = c.header();
  h.mutable_hello()->set_size(4);
  h.mutable_hello()->set_host("node1");
  h.mutable_hello()->set_config_digest(kDigest);
  const std::string whole = h.SerializeAsString();
  for (std::size_t n = 1; n < whole.size(); ++n) c.raw({whole.substr(0, n)}, "truncated header");
  for (std::uint32_t v : {0u, 1u, 3u, 77u, 0x7fffffffu}) {
    auto x = h;
    x.set_version(static_cast<wire::Version>(v));
    c.send(x, "wrong version");
  }
  auto hello = [&](std::uint32_t rank, std::uint32_t size, const std::string& host, std::uint64_t run = 0) {
    auto x = c.header(rank, run);
    x.mutable_hello()->set_size(size);
    x.mutable_hello()->set_host(host);
    c.send(x, "absurd hello");
  };
  hello(0, 0, "n");
  hello(5, 2, "n");
  hello(0, 1u << 31, "n");
  hello(0, (1u << 31) - 1, "n");
  hello(0, 0xffffffffu, "n");
  hello(0, 2, std::string(100000, 'h'));
  hello(0, 2, "node\n[error] forged log line");
  hello(0, 2, std::string("node\x1b]0;pwned\x07", 15));
  // A flood of hellos of random runs (each would be a new run).
  for (int i = 0; i < 500; ++i) {
    auto x = c.header(0, rng() | 1);
    x.mutable_hello()->set_size(1 + std::uint32_t(rng() % 64));
    x.mutable_hello()->set_host("flood");
    c.send(x, "hello flood");
  }
  // Messages of runs that never said hello.
  for (int i = 0; i < 50; ++i) {
    auto x = c.header(std::uint32_t(rng() % 4), rng() | 1);
    switch (i % 4) {
      case 0:
        x.mutable_end_of_frame()->set_frame(rng());
        break;
      case 1:
        x.mutable_payload()->set_kind(wire::PAYLOAD_KIND_DENSFIELD);
        break;
      case 2:
        x.mutable_config()->set_parameter_text(kPrm);
        break;
      default:
        x.mutable_bye();
    }
    c.send(x, "unknown run");
  }
  if (good_run) {
    // The good run's id, as ranks it does not have, and hellos that contradict it: refused, harmless.
    auto x = c.header(good_ranks + 3, good_run);
    x.mutable_end_of_frame()->set_frame(0);
    c.send(x, "foreign rank of a live run");
    x = c.header(good_ranks, good_run);
    x.mutable_payload()->set_kind(wire::PAYLOAD_KIND_DENSFIELD);
    c.send(x, std::string(64, '\0'), "foreign rank of a live run");
    hello(0, good_ranks + 1, "n", good_run);
    hello(good_ranks + 7, good_ranks, "n", good_run);
  }
}

// Everything that needs the own run to be known: configs, payloads, frames.
std::uint64_t in_run(Client& c, bool big) {
  auto hello = c.header();
  hello.mutable_hello()->set_size(1);
  hello.mutable_hello()->set_host("hostile");
  hello.mutable_hello()->set_config_digest(kDigest);
  c.send(hello, nullptr);
  auto config = [&](std::vector<long long> domain, double dx) {
    auto h = c.header();
    auto* x = h.mutable_config();
    x->set_parameter_text(kPrm);
    x->set_parameter_path("hostile.prm");
    for (long long n : domain) x->add_domain(std::int32_t(n));
    x->set_dx(dx);
    x->set_config_digest(kDigest);
    return h;
  };
  for (const auto& d : std::vector<std::vector<long long>>{
           {8, 6}, {0, 6, 4}, {8, -6, 4}, {8, 6, 1 << 30}, {1 << 16, 1 << 16, 1 << 16}, {8, 6, 4, 2}})
    c.send(config(d, 1), "absurd config");
  for (double dx : {kNaN, kInf, -1.0, 0.0, 1e300}) c.send(config({8, 6, 4}, dx), "absurd config");
  {
    auto h = config({8, 6, 4}, 1);
    for (int i = 0; i < 1100; ++i) h.mutable_config()->add_resources()->set_index(std::uint32_t(i));
    c.send(h, "absurd config");
    h = config({8, 6, 4}, 1);
    h.mutable_config()->set_parameter_path("a\nb");
    c.send(h, "absurd config");
    if (big) {
      h = config({8, 6, 4}, 1);
      h.mutable_config()->set_parameter_text(std::string(17 << 20, ' '));
      c.send(h, "absurd config");
    }
    h = c.header(1);
    h.mutable_config();
    c.send(h, "absurd config");  // from a rank the run does not have
  }
  c.send(config({8, 6, 4}, 1), nullptr);  // the run's configuration

  // Payload headers: enums, counts, boxes, sizes.
  const std::string eight(8, '\0');
  auto dens = [&](std::uint64_t f) {
    auto h = c.payload(f, wire::PAYLOAD_KIND_DENSFIELD, wire::VALUE_TYPE_FLOAT64, 1);
    Client::box(h, {1, 1, 1}, {1, 1, 1});
    return h;
  };
  std::uint64_t f = 100;  // frames of malformed payloads: discarded or never completed
  auto bad = [&](auto edit, const std::string& bulk, const char* what) {
    auto h = dens(f);
    edit(*h.mutable_payload());
    c.send(h, bulk, what);
  };
  using P = wire::Payload;
  bad([](P& p) { p.set_kind(wire::PAYLOAD_KIND_UNSPECIFIED); }, eight, "unknown enum");
  bad([](P& p) { p.set_kind(static_cast<wire::PayloadKind>(99)); }, eight, "unknown enum");
  bad([](P& p) { p.set_type(static_cast<wire::ValueType>(42)); }, eight, "unknown enum");
  bad([](P& p) { p.set_encoding(static_cast<wire::Encoding>(9)); }, eight, "unknown enum");
  bad([](P& p) { p.set_kind(wire::PAYLOAD_KIND_SURFACE), p.set_sub(17); }, eight, "unknown enum");
  bad([](P& p) { p.set_components(0); }, eight, "absurd count");
  bad([](P& p) { p.set_components(0xffffffffu); }, eight, "absurd count");
  bad([](P& p) { p.set_item(0xffffffffu); }, eight, "absurd count");
  bad([](P& p) { p.set_patch(0xffffffffu); }, eight, "absurd count");
  bad([](P& p) { p.set_kind(wire::PAYLOAD_KIND_OBJECTS), p.set_records(~0ull); }, eight, "absurd count");
  bad([](P& p) { p.mutable_box()->set_xlo(std::numeric_limits<int>::min()); }, eight, "absurd box");
  bad([](P& p) { p.mutable_box()->set_xhi(std::numeric_limits<int>::max()); }, eight, "absurd box");
  bad([](P& p) { p.mutable_box()->set_xlo(3); }, eight, "absurd box");
  bad([](P& p) { p.clear_box(); }, eight, "absurd box");
  bad([](P& p) { p.mutable_box()->set_xhi(1 << 20), p.mutable_box()->set_yhi(1 << 20); }, eight,
      "huge declared size");
  bad(
      [](P& p) {
        p.mutable_box()->set_xhi(1 << 24), p.mutable_box()->set_yhi(1 << 24), p.set_components(1024);
      },
      eight, "huge declared size");
  bad([](P&) {}, std::string(7, '\0'), "bulk size");
  bad([](P&) {}, std::string(9, '\0'), "bulk size");
  {
    auto h = dens(f);
    c.raw({h.SerializeAsString()}, "bulk size");  // no bulk part
    c.raw({h.SerializeAsString(), eight, eight}, "bulk size");
    h = c.header();
    c.send(h, "no body");
    h.mutable_ack()->set_frames_received(5);
    c.send(h, "no body");
  }
  // Boxes outside the domain (or the item's box), every kind: each discards its frame.
  ++f;
  for (auto [kind, sub] : {std::pair{wire::PAYLOAD_KIND_DENSFIELD, 0u},
                           {wire::PAYLOAD_KIND_CELLFIELD, 0u},
                           {wire::PAYLOAD_KIND_SURFACE, std::uint32_t(wire::SURFACE_PART_LIQUID)},
                           {wire::PAYLOAD_KIND_SURFACE, std::uint32_t(wire::SURFACE_PART_BAND)}}) {
    for (auto [lo, hi] : {std::pair{std::array<int, 3>{0, 1, 1}, std::array<int, 3>{2, 2, 2}},
                          {std::array<int, 3>{1, 1, 1}, std::array<int, 3>{9, 6, 4}},
                          {std::array<int, 3>{-100, -100, -100}, std::array<int, 3>{-99, -99, -99}},
                          {std::array<int, 3>{7, 5, 4}, std::array<int, 3>{8, 6, 5}}}) {
      const bool grid_mask = kind != wire::PAYLOAD_KIND_DENSFIELD;
      auto h = c.payload(f, kind, grid_mask ? wire::VALUE_TYPE_UINT8 : wire::VALUE_TYPE_FLOAT64, 1, sub);
      Client::box(h, lo, hi);
      const std::size_t n = std::size_t(hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1);
      std::string bulk;
      if (grid_mask)
        Client::mask(h, std::vector<std::uint8_t>(n, 1), &bulk);
      else
        bulk = std::string(n * 8, '\0');
      c.send(h, bulk, "box outside the domain");
      c.end(f, 1);
      ++f;
    }
  }
  // Bad masks: flag and item beyond the configuration, bytes that are no mask, a wrong digest, unchanged
  // pieces the server never had or with bytes.
  auto cell = [&](std::uint64_t frame) {
    auto h = c.payload(frame, wire::PAYLOAD_KIND_CELLFIELD, wire::VALUE_TYPE_UINT8, 1);
    Client::box(h, {1, 1, 1}, {8, 1, 1});
    return h;
  };
  const std::vector<std::uint8_t> row(8, 1);
  for (int k = 0; k < 8; ++k) {
    auto h = cell(f);
    std::string bulk;
    Client::mask(h, row, &bulk);
    auto* p = h.mutable_payload();
    switch (k) {
      case 0:
        p->set_sub(3);
        break;
      case 1:
        p->set_item(2);
        break;
      case 2:
        bulk = "\xff\xff";
        break;
      case 3:
        p->set_digest(p->digest() ^ 1);
        break;
      case 4:
        p->set_unchanged(true), bulk.clear(), p->set_patch(77);
        break;
      case 5:
        p->set_unchanged(true);
        break;
      case 6:
        p->set_encoding(wire::ENCODING_RUNS),
            bulk = std::string("\x80\x80\x80\x80\x80\x80\x80\x80\x80\x80", 10);
        break;
      default:
        p->set_kind(wire::PAYLOAD_KIND_SURFACE), p->set_unchanged(true), bulk.clear();
    }
    c.send(h, bulk, "bad mask");
    c.end(f, 1);
    ++f;
  }
  // A mask flood: more pieces than a rank may store (4096), each a new patch number.
  for (std::uint32_t patch = 0; patch < 4200; ++patch) {
    auto h = cell(f);
    h.mutable_payload()->set_patch(patch);
    std::string bulk;
    Client::mask(h, row, &bulk);
    c.send(h, bulk, "mask flood");
  }
  c.end(f, 4200);
  ++f;
  // A flood of `unchanged` pieces the server never had: each refused, none stored.
  for (std::uint32_t patch = 0; patch < 2000; ++patch) {
    auto h = cell(f);
    h.mutable_payload()->set_patch(10000 + patch);
    h.mutable_payload()->set_unchanged(true);
    c.send(h, std::string(), "unchanged flood");
  }
  c.end(f, 2000);
  ++f;
  // End-of-frames that do not add up.
  c.end(f, 5, "end of frame");  // announces 5, none came
  ++f;
  c.end(f, 0, "end of frame", false, kDigest ^ 1);  // another configuration
  ++f;
  c.end(f, 0, "end of frame", true);  // dropped
  ++f;
  c.end(~0ull, 0, "end of frame");  // the last frame number there is
  // A payload beyond the frame of a huge declared box, and a big one outside the domain.
  if (big) {
    auto h = c.payload(f, wire::PAYLOAD_KIND_DENSFIELD, wire::VALUE_TYPE_FLOAT64, 1);
    Client::box(h, {1, 1, 1}, {1 << 12, 1 << 10, 1});  // 4 Mi cells, 32 MiB, outside the domain
    c.send(h, std::string(std::size_t(8) << 22, '\0'), "box outside the domain");
    c.end(f, 1);
    ++f;
  }
  return f;
}

// Frames of NaN, infinities and absurd objects (well formed: written, with their problems counted), then
// valid ones. Returns the number of frames sent.
std::uint64_t values(Client& c, std::uint64_t first, int valid) {
  std::vector<double> dens(kCells, 0.5);
  dens[0] = kNaN, dens[1] = kInf, dens[2] = -kInf, dens[3] = 1e308, dens[4] = -1e308;
  std::vector<Record> objects{sphere(1, 2, 2, 2), sphere(2, 6, 4, 2)};
  Record r = sphere(3, kNaN, 1, 1);
  objects.push_back(r);
  r = sphere(4, 1, 1, 1), r[rec::kSize] = kInf, objects.push_back(r);
  r = sphere(5, 1, 1, 1), r[rec::kRotation] = 2, objects.push_back(r);
  r = sphere(6, 1, 1, 1), r[rec::kSize] = 1e300, objects.push_back(r);
  r = sphere(7, 1e200, 1, 1), objects.push_back(r);
  r = sphere(8, 1, 1, 1), r[rec::kForce] = 1e300, objects.push_back(r);
  objects.push_back(sphere(1, 3, 3, 3));  // a duplicate id
  std::vector<float> fill = surface_fill(), normals = surface_normals();
  fill[3] = std::nanf(""), fill[11] = std::numeric_limits<float>::infinity(), fill[27] = 3e38f;
  normals[9] = std::nanf(""), normals[34] = -std::numeric_limits<float>::infinity();
  std::uint64_t f = first;
  c.frame(f++, dens, objects, fill, normals);
  for (int k = 0; k < valid; ++k) {
    std::vector<double> d(kCells);
    for (int i = 0; i < kCells; ++i) d[std::size_t(i)] = (i % 8) / 8.0;
    c.frame(f++, d, {sphere(1, 2 + k, 2, 2), sphere(2, 6, 4, 2)}, surface_fill(), surface_normals());
  }
  return f - first;
}

bool exists(const std::string& p) {
  struct stat st;
  return !p.empty() && ::stat(p.c_str(), &st) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(
        stderr,
        "usage: %s ENDPOINT [--good-run HEX --good-ranks N] [--own-frames K] [--until FILE] [--big]\n",
        argv[0]);
    return 2;
  }
  const std::string endpoint = argv[1];
  std::uint64_t good_run = 0;
  std::uint32_t good_ranks = 0;
  int own = -1;
  std::string until, round_done;
  bool big = false;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--good-run" && i + 1 < argc)
      good_run = std::strtoull(argv[++i], nullptr, 16);
    else if (a == "--good-ranks" && i + 1 < argc)
      good_ranks = std::uint32_t(std::atoi(argv[++i]));
    else if (a == "--own-frames" && i + 1 < argc)
      own = std::atoi(argv[++i]);
    else if (a == "--until" && i + 1 < argc)
      until = argv[++i];
    else if (a == "--round-done" && i + 1 < argc)
      round_done = argv[++i];
    else if (a == "--big")
      big = true;
    else
      return std::fprintf(stderr, "unknown argument %s\n", a.c_str()), 2;
  }
  std::mt19937_64 rng(std::random_device{}());
  const std::uint64_t run = rng() | 1;
  Client c(endpoint, run);
  if (big) {
    // One part beyond ZMQ_MAXMSGSIZE (1 GiB), from its own connection: the server drops the connection
    // after reading its length, before allocating it. The pages are never written: the client's memory
    // stays the zero page.
    const std::size_t n = (std::size_t(1) << 30) + 1;
    void* huge = std::calloc(n, 1);
    if (huge) {
      zmq::socket_t s(c.context(), zmq::socket_type::dealer);
      s.set(zmq::sockopt::linger, 0);
      // Sent until the server drops the connection (or for at most 30 s: a server without the cap reads
      // it all, and its RSS shows it).
      if (zmq_socket_monitor(s.handle(), "inproc://hostile-big", ZMQ_EVENT_DISCONNECTED) != 0) return 1;
      zmq::socket_t monitor(c.context(), zmq::socket_type::pair);
      monitor.connect("inproc://hostile-big");
      s.connect(endpoint);
      s.send(zmq::message_t(huge, n, [](void* d, void*) { std::free(d); }), zmq::send_flags::none);
      ++c.tried()["part beyond ZMQ_MAXMSGSIZE"];
      zmq::pollitem_t item{monitor.handle(), 0, ZMQ_POLLIN, 0};
      const bool dropped = zmq::poll(&item, 1, std::chrono::seconds(30)) > 0;
      std::printf("the part beyond ZMQ_MAXMSGSIZE: %s\n",
                  dropped ? "the server dropped the connection" : "still connected after 30 s");
      zmq_socket_monitor(s.handle(), nullptr, 0);
    }
  }
  if (!until.empty() && !c.open_sentinel(rng() | 1, std::chrono::seconds(120)))
    return std::fprintf(stderr, "the server did not answer the sentinel Hello within 120 s\n"), 1;
  {
    // The own run first: a server of one run at a time serves the first that says hello, and a server of
    // many would otherwise meet it after the hello flood, perhaps with every place taken (then its inputs
    // below would be refused as a run's that never said hello, and never judged as the run's own).
    auto h = c.header();
    h.mutable_hello()->set_size(1);
    h.mutable_hello()->set_host("hostile");
    h.mutable_hello()->set_config_digest(kDigest);
    c.send(h, nullptr);
  }
  int rounds = 0;
  std::uint64_t frames = 0;
  do {
    stateless(c, rng, good_run, good_ranks);
    const std::uint64_t next = in_run(c, big && rounds == 0);
    if (own >= 0 && rounds == 0) frames = values(c, next, own);
    ++rounds;
    if (!round_done.empty()) std::fclose(std::fopen(round_done.c_str(), "w"));
    // Between rounds the solver streaming beside it gets the CPU (the test machine may have two cores).
    if (!until.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  } while (!until.empty() && !exists(until) && rounds < 10000);
  // Inputs of the own run that are well-formed messages whose frame is judged in the run: the server
  // discards that frame (or never completes it) instead of rejecting the message.
  static const std::set<std::string> judged_in_run{"box outside the domain", "bad mask", "mask flood",
                                                   "unchanged flood", "end of frame"};
  std::uint64_t total = 0, must_reject = 0;
  for (const auto& [what, n] : c.tried()) total += n, must_reject += judged_in_run.count(what) ? 0 : n;
  std::printf("rounds: %d\n", rounds);
  for (const auto& [what, n] : c.tried()) std::printf("  %-32s %llu\n", what.c_str(), (unsigned long long)n);
  std::printf("malformed inputs tried: %llu\n", (unsigned long long)total);
  std::printf("inputs the server must reject: %llu\n", (unsigned long long)must_reject);
  std::fflush(stdout);
  // Beside a live run the test counts the server's rejections next: they must all have been read. The
  // server may still be reading the barrage (it reads every connection in turn), so it is asked.
  if (!until.empty() && !c.read_by_server(std::chrono::seconds(120)))
    return std::fprintf(stderr, "the server did not answer the sentinel Hello within 120 s\n"), 1;
  if (own >= 0) {
    // The frames of NaN and absurd objects and the valid ones all reached the server whole: it still serves
    // this run after everything above.
    // Whole frames: those of values, and the empty frame 2^64-1 (an end-of-frame of 0 messages is a frame).
    const bool ok = c.acked(frames + 1, ~0ull, std::chrono::seconds(60));
    std::printf("own frames %s\n", ok ? "acknowledged" : "NOT acknowledged");
    return ok ? 0 : 1;
  }
  return 0;
}
