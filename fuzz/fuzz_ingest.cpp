// A whole Ingest (server/src/ingest.hpp) over a real ROUTER socket (inproc), fed a sequence of messages
// that the input spells out: Hellos, Configs, Payloads of every kind (well-formed ones with fuzzed
// fields and bulk, and raw fuzzed ones), EndOfFrames, Byes, Heartbeats, undecodable bytes, and time passing
// for the Acks. Several ranks, few frame numbers, so that the state (frame assembly, the masks that
// `unchanged` stands for, refused ranks, frames waiting for the Config, Acks) is exercised, not only the
// parsing. An input that starts with session.hpp's mark is instead a recorded session, replayed message by
// message (the seeds are real sessions, make_seeds.cpp). What a frame handed on must be (checked on every
// delivery):
//   - each frame number is delivered at most once;
//   - every payload has its bulk; a raw payload's bulk is exactly its values; every mask decodes over its
//     box (the stages decode without checking again);
//   - every CellField payload lies in a CellField of the run, on one of its flags;
//   - no payload comes from a rank whose Hello carried another configuration digest than the run's.
#include <fuzzer/FuzzedDataProvider.h>
#include <spdlog/spdlog.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "decode.hpp"
#include "ingest.hpp"
#include "parts.hpp"
#include "povstream/wire/cell_mask.hpp"
#include "run_fixture.hpp"
#include "session.hpp"

namespace server = povstream::server;
namespace wire = povstream::wire;
using povstream::fuzz::kDigest;
using povstream::fuzz::kRun;

namespace {

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz_ingest: %s\n", what.c_str());
  std::abort();
}

// FUZZ_VERBOSE=1: what was refused and delivered, to see what an input does (never while fuzzing).
bool verbose() {
  static const bool v = std::getenv("FUZZ_VERBOSE") != nullptr;
  return v;
}

constexpr std::uint32_t kRanks = 4;          // ranks numbers drawn from 0..kRanks (one too many)
constexpr std::uint64_t kFrames = 6;         // frame numbers drawn from 0..kFrames-1
constexpr std::size_t kMaxCells = 1u << 12;  // cells of a generated mask or field piece
constexpr std::size_t kMaxMessages = 256;    // messages per input

// What the harness knows about the ranks: the digest of each one's last Hello.
struct Model {
  std::map<std::uint32_t, std::uint64_t> hello_digest;
  std::set<std::uint64_t> delivered;
};

void check_delivery(Model& m, const server::RunConfig& run, const server::CompleteFrame& f) {
  if (!m.delivered.insert(f.frame).second) fail("frame " + std::to_string(f.frame) + " delivered twice");
  for (const auto& [kind, list] : f.payloads)
    for (const server::Payload& p : list) {
      if (p.kind != kind) fail("a payload filed under another kind");
      if (!p.bulk) fail("a payload without its bulk");
      const auto it = m.hello_digest.find(static_cast<std::uint32_t>(p.rank));
      if (it == m.hello_digest.end() || it->second != run.digest)
        fail("frame " + std::to_string(f.frame) + " holds data of rank " + std::to_string(p.rank) +
             ", whose Hello carried another configuration");
      const bool mask =
          p.kind == server::PayloadKind::CellField || (p.kind == server::PayloadKind::Surface && p.gridded);
      const std::uint64_t n = p.gridded ? static_cast<std::uint64_t>(p.box.cells()) : p.records;
      if (mask) {
        const std::string why =
            wire::check_cell_mask(static_cast<wire::Encoding>(p.encoding),
                                  static_cast<const std::uint8_t*>(p.data()), p.bytes(), n);
        if (!why.empty()) fail("a delivered mask does not decode: " + why);
      } else if (static_cast<unsigned __int128>(n) * unsigned(p.components) * server::value_size(p.type) !=
                 p.bytes()) {
        fail("a delivered raw payload whose bulk is not its values");
      }
      if (p.kind == server::PayloadKind::CellField) {
        const std::string why = server::check_placement(run, p);
        if (!why.empty()) fail("a delivered CellField payload: " + why);
      }
    }
}

class Harness {
 public:
  explicit Harness(zmq::socket_t& router) {
    server::IngestOptions o;
    o.max_pending = 4;  // small, so that the bound on pending frames is reached
    o.instance = 0x1234;
    ingest_ = std::make_unique<server::Ingest>(
        router, o,
        [](const std::string& why) {
          if (verbose()) std::fprintf(stderr, "refused: %s\n", why.c_str());
        },
        [this](std::shared_ptr<const server::RunConfig> run, server::CompleteFrame f) {
          if (!run) fail("a frame delivered without a configuration");
          if (verbose())
            std::fprintf(stderr, "delivered frame %llu\n", static_cast<unsigned long long>(f.frame));
          check_delivery(model_, *run, f);
        });
  }

  // A recorded session (session.hpp): each message as it is, its Header decoded for the model only.
  void replay(std::string_view in) {
    std::size_t begin = 0, n = 0;
    while (begin <= in.size() && n++ < kMaxMessages) {
      std::size_t end = in.find(povstream::fuzz::kMessageSeparator, begin);
      if (end == std::string_view::npos) end = in.size();
      const std::string_view m = in.substr(begin, end - begin);
      auto parts = povstream::fuzz::split_parts(reinterpret_cast<const std::uint8_t*>(m.data()), m.size());
      wire::Header h;
      if (server::decode_header(parts, &h).empty()) {
        if (verbose()) std::fprintf(stderr, "recorded: %s\n", h.ShortDebugString().c_str());
        note(h);
      } else if (verbose()) {
        std::fprintf(stderr, "recorded: a message whose header does not decode\n");
      }
      ingest_->handle(parts);
      ingest_->send_due_acks(std::chrono::steady_clock::now());
      begin = end + povstream::fuzz::kMessageSeparator.size();
    }
  }

  void run(FuzzedDataProvider& in) {
    auto now = std::chrono::steady_clock::time_point{} + std::chrono::hours(1);
    for (std::size_t n = 0; n < kMaxMessages && in.remaining_bytes() > 0; ++n) {
      switch (in.ConsumeIntegralInRange<int>(0, 10)) {
        case 0:
          hello(in);
          break;
        case 1:
          config(in);
          break;
        case 2:
          densfield(in);
          break;
        case 3:
          mask(in);
          break;
        case 4:
          any_payload(in);
          break;
        case 5:
          end_of_frame(in);
          break;
        case 6:
          bye(in);
          break;
        case 7:
          other(in);
          break;
        case 8:
          raw(in);
          break;
        case 9:
          now += std::chrono::milliseconds(in.ConsumeIntegralInRange<int>(0, 1000));
          break;
        default:
          start(in);
          break;
      }
      ingest_->send_due_acks(now);
      (void)ingest_->run_over();
      if (ingest_->pending() > 4 + 1) fail("more frames pending than max_pending");
    }
  }

 private:
  wire::Header header(FuzzedDataProvider& in) {
    wire::Header h;
    h.set_version(in.ConsumeProbability<float>() < 0.97f ? wire::VERSION_CURRENT : wire::VERSION_1);
    h.set_run_id(in.ConsumeProbability<float>() < 0.95f ? kRun : in.ConsumeIntegral<std::uint64_t>());
    h.set_rank(in.ConsumeIntegralInRange<std::uint32_t>(0, kRanks));
    return h;
  }
  std::uint64_t digest(FuzzedDataProvider& in) {
    return in.ConsumeProbability<float>() < 0.9f ? kDigest : in.ConsumeIntegralInRange<std::uint64_t>(0, 2);
  }
  std::uint64_t frame(FuzzedDataProvider& in) {
    return in.ConsumeIntegralInRange<std::uint64_t>(0, kFrames - 1);
  }
  std::string identity(FuzzedDataProvider& in) {
    return "peer-" + std::to_string(in.ConsumeIntegralInRange<int>(0, 5));
  }

  void send(const std::string& id, const wire::Header& h, const std::string* bulk = nullptr) {
    std::vector<zmq::message_t> parts;
    parts.emplace_back(id.data(), id.size());
    parts.emplace_back(h.SerializeAsString());
    if (bulk) parts.emplace_back(bulk->data(), bulk->size());
    if (verbose()) std::fprintf(stderr, "%s: %s\n", id.c_str(), h.ShortDebugString().c_str());
    note(h);
    ingest_->handle(parts);
  }
  // The digest a rank's Hello carried, as the server will compare it (a Hello it refuses changes nothing).
  // A Hello the server takes (the checks it refuses one by: a hostile host name, an absurd size) sets the
  // rank's digest; a refused one changes nothing.
  void note(const wire::Header& h) {
    if (!h.has_hello() || h.version() != wire::VERSION_CURRENT) return;
    if (!server::check_hello(h).empty()) return;
    const std::uint32_t size = h.hello().size();
    if (size == 0 || h.rank() >= size) return;
    if (!ranks_) ranks_ = size, run_ = h.run_id();
    if (size != ranks_ || h.run_id() != run_) return;
    model_.hello_digest[h.rank()] = h.hello().config_digest();
  }

  void hello(FuzzedDataProvider& in) {
    wire::Header h = header(in);
    auto* m = h.mutable_hello();
    m->set_size(in.ConsumeProbability<float>() < 0.9f ? in.ConsumeIntegralInRange<std::uint32_t>(0, kRanks)
                                                      : in.ConsumeIntegral<std::uint32_t>());
    m->set_config_digest(digest(in));
    m->set_host(in.ConsumeRandomLengthString(16));
    m->set_resent(in.ConsumeBool());
    m->set_next_frame(frame(in));
    send(identity(in), h);
  }
  // Hellos from ranks 0..size-1 with the run's digest and rank 0's Config: most inputs start so.
  void start(FuzzedDataProvider& in) {
    const std::uint32_t size = in.ConsumeIntegralInRange<std::uint32_t>(1, kRanks);
    for (std::uint32_t r = 0; r < size; ++r) {
      wire::Header h;
      h.set_version(wire::VERSION_CURRENT);
      h.set_run_id(kRun);
      h.set_rank(r);
      h.mutable_hello()->set_size(size);
      h.mutable_hello()->set_config_digest(kDigest);
      send("peer-" + std::to_string(r), h);
    }
    if (in.ConsumeBool())
      send_config(kRun, 0, povstream::fuzz::kParameterText, povstream::fuzz::kDomain, 1.0, kDigest, {});
  }
  void config(FuzzedDataProvider& in) {
    wire::Header h = header(in);
    const bool fixed = in.ConsumeProbability<float>() < 0.8f;
    std::string text = fixed ? povstream::fuzz::kParameterText : in.ConsumeRandomLengthString(512);
    std::array<int, 3> domain = povstream::fuzz::kDomain;
    if (in.ConsumeProbability<float>() < 0.1f)
      for (int& d : domain) d = in.ConsumeIntegral<int>();
    const double dx = in.ConsumeProbability<float>() < 0.9f ? 1.0 : in.ConsumeFloatingPoint<double>();
    std::map<int, std::string> res;
    if (in.ConsumeProbability<float>() < 0.1f)
      res[in.ConsumeIntegralInRange<int>(0, 3)] = in.ConsumeRandomLengthString(32);
    send_config(h.run_id(), h.rank(), text, domain, dx, digest(in), res, h.version());
  }
  void send_config(std::uint64_t run, std::uint32_t rank, const std::string& text,
                   const std::array<int, 3>& domain, double dx, std::uint64_t dig,
                   const std::map<int, std::string>& res, int version = wire::VERSION_CURRENT) {
    wire::Header h;
    h.set_version(static_cast<wire::Version>(version));
    h.set_run_id(run);
    h.set_rank(rank);
    auto* c = h.mutable_config();
    c->set_parameter_path("fuzz.prm");
    c->set_parameter_text(text);
    for (int d : domain) c->add_domain(d);
    c->set_dx(dx);
    c->set_config_digest(dig);
    for (const auto& [i, content] : res) {
      auto* r = c->add_resources();
      r->set_index(static_cast<std::uint32_t>(i));
      r->set_file("res" + std::to_string(i) + ".inc");
      r->set_content(content);
    }
    send("peer-0", h);
  }
  // A small box around the domain (8 x 4 x 4), sometimes outside it.
  void box(FuzzedDataProvider& in, wire::CellBox* b) {
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = in.ConsumeIntegralInRange<int>(0, 9);
      hi[a] = lo[a] + in.ConsumeIntegralInRange<int>(-1, 8);
    }
    if (in.ConsumeProbability<float>() < 0.03f)
      for (int a = 0; a < 3; ++a) lo[a] = in.ConsumeIntegral<int>(), hi[a] = in.ConsumeIntegral<int>();
    b->set_xlo(lo[0]), b->set_ylo(lo[1]), b->set_zlo(lo[2]);
    b->set_xhi(hi[0]), b->set_yhi(hi[1]), b->set_zhi(hi[2]);
  }
  // Cells of a box if it is one a generated payload can fill (not empty, at most kMaxCells), else 0.
  static std::size_t cells(const wire::CellBox& b) {
    const long long x = static_cast<long long>(b.xhi()) - b.xlo() + 1,
                    y = static_cast<long long>(b.yhi()) - b.ylo() + 1,
                    z = static_cast<long long>(b.zhi()) - b.zlo() + 1;
    if (x <= 0 || y <= 0 || z <= 0 || x > long(kMaxCells) || y > long(kMaxCells) || z > long(kMaxCells))
      return 0;
    return x * y * z <= long(kMaxCells) ? std::size_t(x * y * z) : 0;
  }
  void densfield(FuzzedDataProvider& in) {
    wire::Header h = header(in);
    auto* p = h.mutable_payload();
    p->set_frame(frame(in));
    p->set_kind(wire::PAYLOAD_KIND_DENSFIELD);
    p->set_item(in.ConsumeIntegralInRange<std::uint32_t>(0, 1));
    p->set_patch(in.ConsumeIntegralInRange<std::uint32_t>(0, 1));
    p->set_encoding(wire::ENCODING_RAW);
    p->set_type(in.ConsumeBool() ? wire::VALUE_TYPE_FLOAT64 : wire::VALUE_TYPE_FLOAT32);
    p->set_components(1);
    box(in, p->mutable_box());
    std::size_t bytes = cells(p->box()) * (p->type() == wire::VALUE_TYPE_FLOAT64 ? 8 : 4);
    if (in.ConsumeProbability<float>() < 0.1f) bytes = in.ConsumeIntegralInRange<std::size_t>(0, 64);
    std::string bulk = in.ConsumeBytesAsString(std::min<std::size_t>(bytes, in.remaining_bytes()));
    bulk.resize(bytes, '\0');
    send(identity(in), h, &bulk);
  }
  // A CellField or Surface mask: a real encoding of fuzzed cells, or fuzzed bytes; sometimes `unchanged`.
  void mask(FuzzedDataProvider& in) {
    wire::Header h = header(in);
    auto* p = h.mutable_payload();
    p->set_frame(frame(in));
    const bool surface = in.ConsumeProbability<float>() < 0.2f;
    p->set_kind(surface ? wire::PAYLOAD_KIND_SURFACE : wire::PAYLOAD_KIND_CELLFIELD);
    p->set_item(in.ConsumeIntegralInRange<std::uint32_t>(0, 2));
    p->set_sub(surface ? (in.ConsumeBool() ? wire::SURFACE_PART_LIQUID : wire::SURFACE_PART_BAND)
                       : in.ConsumeIntegralInRange<std::uint32_t>(0, 2));
    p->set_patch(in.ConsumeIntegralInRange<std::uint32_t>(0, 1));
    p->set_type(wire::VALUE_TYPE_UINT8);
    p->set_components(1);
    box(in, p->mutable_box());
    const std::size_t n = cells(p->box());
    std::vector<std::uint8_t> m(n);
    const std::uint8_t density = in.ConsumeIntegral<std::uint8_t>();
    for (auto& c : m) c = in.remaining_bytes() > 0 ? in.ConsumeIntegral<std::uint8_t>() < density : 0;
    std::vector<std::uint8_t> bytes;
    wire::Encoding e = wire::encode_cell_mask(m.data(), m.size(), bytes);
    if (in.ConsumeProbability<float>() < 0.1f) {
      e = static_cast<wire::Encoding>(in.ConsumeIntegralInRange<int>(0, 3));
      const std::string raw = in.ConsumeRandomLengthString(64);
      bytes.assign(raw.begin(), raw.end());
    }
    p->set_encoding(e);
    p->set_digest(in.ConsumeProbability<float>() < 0.95f
                      ? wire::cell_mask_digest(e, bytes.data(), bytes.size())
                      : in.ConsumeIntegral<std::uint64_t>());
    const bool unchanged = in.ConsumeProbability<float>() < 0.4f;
    p->set_unchanged(unchanged);
    std::string bulk = unchanged && in.ConsumeProbability<float>() < 0.95f
                           ? std::string()
                           : std::string(bytes.begin(), bytes.end());
    send(identity(in), h, &bulk);
  }
  // Any payload at all: every field drawn from the input, and a bulk of fuzzed bytes.
  void any_payload(FuzzedDataProvider& in) {
    wire::Header h = header(in);
    auto* p = h.mutable_payload();
    p->set_frame(frame(in));
    p->set_kind(static_cast<wire::PayloadKind>(in.ConsumeIntegralInRange<int>(0, 5)));
    p->set_item(in.ConsumeIntegralInRange<std::uint32_t>(0, 2));
    p->set_sub(in.ConsumeIntegralInRange<std::uint32_t>(0, 5));
    p->set_patch(in.ConsumeIntegralInRange<std::uint32_t>(0, 2));
    p->set_encoding(static_cast<wire::Encoding>(in.ConsumeIntegralInRange<int>(0, 4)));
    p->set_type(static_cast<wire::ValueType>(in.ConsumeIntegralInRange<int>(0, 6)));
    p->set_components(in.ConsumeIntegralInRange<std::uint32_t>(0, 4));
    if (in.ConsumeBool())
      box(in, p->mutable_box());
    else
      p->set_records(in.ConsumeIntegralInRange<std::uint64_t>(0, 16));
    p->set_digest(in.ConsumeIntegral<std::uint64_t>());
    p->set_unchanged(in.ConsumeBool());
    const std::string bulk = in.ConsumeRandomLengthString(256);
    if (in.ConsumeProbability<float>() < 0.05f) {  // no bulk part, or two
      wire::Header copy = h;
      std::vector<zmq::message_t> parts;
      parts.emplace_back(std::string("peer-1"));
      parts.emplace_back(copy.SerializeAsString());
      if (in.ConsumeBool()) parts.emplace_back(bulk), parts.emplace_back(bulk);
      ingest_->handle(parts);
      return;
    }
    send(identity(in), h, &bulk);
  }
  void end_of_frame(FuzzedDataProvider& in) {
    wire::Header h = header(in);
    auto* e = h.mutable_end_of_frame();
    e->set_frame(frame(in));
    e->set_step(in.ConsumeIntegralInRange<std::int64_t>(-1, 100));
    e->set_messages(in.ConsumeProbability<float>() < 0.95f ? in.ConsumeIntegralInRange<std::uint32_t>(0, 6)
                                                           : in.ConsumeIntegral<std::uint32_t>());
    e->set_dropped(in.ConsumeProbability<float>() < 0.1f);
    e->set_frames_dropped(in.ConsumeIntegralInRange<std::uint64_t>(0, 3));
    e->set_config_digest(digest(in));
    send(identity(in), h);
  }
  void bye(FuzzedDataProvider& in) {
    wire::Header h = header(in);
    auto* b = h.mutable_bye();
    b->set_frames_produced(in.ConsumeIntegralInRange<std::uint64_t>(0, kFrames));
    b->set_frames_sent(in.ConsumeIntegralInRange<std::uint64_t>(0, kFrames));
    b->set_frames_dropped(in.ConsumeIntegralInRange<std::uint64_t>(0, kFrames));
    send(identity(in), h);
  }
  void other(FuzzedDataProvider& in) {  // a Heartbeat, an Ack (never sent to a server) or no body
    wire::Header h = header(in);
    switch (in.ConsumeIntegralInRange<int>(0, 2)) {
      case 0:
        h.mutable_heartbeat();
        break;
      case 1:
        h.mutable_ack()->set_frames_received(1);
        break;
      default:
        break;
    }
    send(identity(in), h);
  }
  void raw(FuzzedDataProvider& in) {  // bytes that may not decode at all, in one to three parts
    std::vector<zmq::message_t> parts;
    const int count = in.ConsumeIntegralInRange<int>(1, 4);
    parts.emplace_back(identity(in));
    for (int i = 1; i < count; ++i) parts.emplace_back(in.ConsumeRandomLengthString(128));
    ingest_->handle(parts);
  }

  Model model_;
  std::uint32_t ranks_ = 0;
  std::uint64_t run_ = 0;
  std::unique_ptr<server::Ingest> ingest_;
};

zmq::context_t* context;
zmq::socket_t* router;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // The log of every refused message would cost most of the time (FUZZ_VERBOSE shows it), and so would
  // protobuf's complaints about invalid UTF-8 in strings.
  spdlog::set_level(verbose() ? spdlog::level::info : spdlog::level::off);
  google::protobuf::SetLogHandler(nullptr);
  context = new zmq::context_t(1);
  router = new zmq::socket_t(*context, zmq::socket_type::router);
  router->bind("inproc://fuzz-ingest");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Harness h(*router);
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  if (text.substr(0, povstream::fuzz::kSessionMark.size()) == povstream::fuzz::kSessionMark) {
    h.replay(text.substr(povstream::fuzz::kSessionMark.size()));
    return 0;
  }
  FuzzedDataProvider in(data, size);
  h.run(in);
  return 0;
}
