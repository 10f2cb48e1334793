// A K-process server against K (`mpiexec -n K bench_cluster`): per server process, its share of a frame
// of R solver ranks (cluster::share_of), ingested by the real Ingest and written by the real stages
// (default_stages()) through the real FramePipeline, as `povstream serve` started as a job of K does.
//
// The frame: a DensField over an N^3 domain split in R blocks (b x b x b, numbered in space order, x
// fastest, so that contiguous shares are slabs), the free surface of a dam-like fill field on the same
// blocks (its band as the adaptor encodes it), a CellField (an obstacle, a floor and scattered cells), and
// 1000 rigid objects, each sent by the rank whose block holds it. Every rank sends the same bytes every
// frame (whole masks: never `unchanged`).
//
// Measured, per frame, on every process, then gathered to process 0, which prints one JSON object:
//   ingest   the time this process takes to decode and assemble its share of a frame: its ranks' messages
//            are queued on an inproc ROUTER first (one DEALER for the share; the bulk parts zero-copy),
//            then the process's Ingest reads and handles them until the frame is delivered. Wall and this
//            thread's CPU time: all processes ingest at once, and with more processes than cores the wall
//            time measures the neighbours too, the CPU time does not. The share of R ranks for the pipeline,
//            and alone for other rank counts (--ingest-ranks: the per-rank cost against the per-byte one).
//   stages   each stage's write() on the writer thread (wall, and bytes this process sent the others in it).
//   publish  from the last process's end of its last stage's write to process 0's commit done (manifest
//            line written): the core's agreement that every part is written, the gather of what each wrote,
//            the read-back for their CRC-32 of the files process 0 wrote alone (a file written together is
//            read back by every process, a K-th each, in its stage) and the commit. steady_clock is the
//            machine's CLOCK_MONOTONIC, one clock for every process on one node.
//   bytes    sent to the other processes (cluster::Comm::bytes_sent: the stages' exchanges and the core's
//            gather) and written into shared files, per frame.
// A frame is measured once the previous one is committed everywhere (a barrier), so the ingest, stage and
// publish times do not overlap; N frames after W warm-up frames.
//
//   mpiexec -n K bench_cluster [--n 128] [--ranks 64] [--frames 8] [--warmup 2] [--ingest-ranks 8,512]
//                              [--out DIR]
#ifndef OMPI_SKIP_MPICXX
#define OMPI_SKIP_MPICXX 1
#endif
#include <mpi.h>
#include <spdlog/spdlog.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "dam_field.hpp"
#include "ingest.hpp"
#include "povstream.pb.h"
#include "povstream/server/cluster/comm.hpp"
#include "povstream/server/cluster/mpi_comm.hpp"
#include "povstream/server/frame_pipeline.hpp"
#include "povstream/server/manifest.hpp"
#include "povstream/server/stage.hpp"
#include "povstream/wire/cell_mask.hpp"
#include "povstream/wire/object_record.hpp"
#include "surface.hpp"

namespace fs = std::filesystem;
namespace wire = povstream::wire;
namespace server = povstream::server;
namespace cluster = povstream::server::cluster;
namespace rec = povstream::wire::object_record;
using povstream::config::CellBox;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::uint64_t kDigest = 0xc1a5;
constexpr int kObjects = 1000;

const char* kParameters =
    "povray {\n"
    "  DensField { field FIELD_DENS; range 0.9..1.1; precision 1; }\n"
    "  CellField { flag { value 1; } }\n"
    "  PovVisType { id 1; texture pigment{ rgb <1,0.3,0.2> }; }\n"
    "  PovVisType { id 2; texture pigment{ rgbf <0.6,0.8,1,0.7> }; }\n"
    "}\n"
    "freesurface { povvistype 2; smoothsurface 0.5; }\n";

double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
double thread_cpu() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
double mono(Clock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

// ---- the frame's messages ----------------------------------------------------------------------------

struct Message {
  wire::Header head;
  std::string bulk;
};

// The solver's ranks: R = b^3 blocks of an n^3 domain, x fastest.
struct Blocks {
  int n = 128, b = 4;
  CellBox of(int r) const {
    const int s = n / b, bx = r % b, by = (r / b) % b, bz = r / (b * b);
    return CellBox{{1 + s * bx, 1 + s * by, 1 + s * bz}, {s * (bx + 1), s * (by + 1), s * (bz + 1)}};
  }
  int owner(double x, double y, double z) const {  // the block holding the point (cell i covers [i-1, i])
    const int s = n / b;
    auto at = [&](double v) { return std::clamp(int(v) / s, 0, b - 1); };
    return at(x) + b * (at(y) + b * at(z));
  }
};

bool solid(int n, int i, int j, int k) {
  const double x = i - 0.5 - 0.5 * n, y = j - 0.5 - 0.5 * n, z = k - 0.5 - 0.4 * n;
  const std::uint32_t h = std::uint32_t(i) * 73856093u ^ std::uint32_t(j) * 19349663u ^ std::uint32_t(k) * 83492791u;
  return k <= 2 || x * x + y * y + z * z <= 0.02 * n * n || h % 61 == 0;
}

Message payload(int rank, wire::PayloadKind kind, wire::ValueType type, int components) {
  Message m;
  m.head.set_version(wire::VERSION_CURRENT);
  m.head.set_rank(std::uint32_t(rank));
  auto* p = m.head.mutable_payload();
  p->set_kind(kind);
  p->set_type(type);
  p->set_components(std::uint32_t(components));
  p->set_encoding(wire::ENCODING_RAW);
  return m;
}

void set_box(wire::Payload* p, const CellBox& b) {
  auto* x = p->mutable_box();
  x->set_xlo(b.lo[0]), x->set_ylo(b.lo[1]), x->set_zlo(b.lo[2]);
  x->set_xhi(b.hi[0]), x->set_yhi(b.hi[1]), x->set_zhi(b.hi[2]);
}

Message mask_payload(int rank, wire::PayloadKind kind, int sub, const CellBox& b, const std::vector<std::uint8_t>& cells) {
  Message m = payload(rank, kind, wire::VALUE_TYPE_UINT8, 1);
  std::vector<std::uint8_t> enc;
  const auto e = wire::encode_cell_mask(cells.data(), cells.size(), enc);
  auto* p = m.head.mutable_payload();
  p->set_sub(std::uint32_t(sub));
  p->set_encoding(wire::Encoding(e));
  p->set_digest(wire::cell_mask_digest(e, enc.data(), enc.size()));
  set_box(p, b);
  m.bulk.assign(enc.begin(), enc.end());
  return m;
}

struct Fields {
  int n;
  std::vector<float> fill;  // the dam's fill levels, x fastest
  std::vector<std::array<double, rec::kDoubles>> objects;
};

Fields make_fields(int n) {
  Fields f{n, povstream::bench::dam(n, 0.3), {}};
  for (int o = 0; o < kObjects; ++o) {  // spread over the domain, deterministic
    std::array<double, rec::kDoubles> r{};
    rec::put_id(r.data(), 0x5000000000000000ull + std::uint64_t(o) * 7919u);
    r[rec::kShape] = rec::kShapeSphere;
    r[rec::kVisType] = 1;
    r[rec::kSize] = 0.6;
    r[rec::kPosition] = n * std::fmod(0.5 + 0.618034 * o, 1.0);
    r[rec::kPosition + 1] = n * std::fmod(0.25 + 0.414214 * o, 1.0);
    r[rec::kPosition + 2] = n * std::fmod(0.75 + 0.732051 * o, 1.0);
    r[rec::kRotation] = 1;
    r[rec::kVelocity] = 0.01;
    r[rec::kForce + 2] = -0.001 * (o % 7);
    f.objects.push_back(r);
  }
  return f;
}

// Rank r's payloads of one frame (the frame numbers are set when they are sent), by kind: what its
// adaptor would send.
std::vector<Message> rank_messages(const Fields& f, const Blocks& bl, int r) {
  const CellBox b = bl.of(r);
  const int n = f.n;
  std::vector<Message> out;
  {  // DensField 0: the block's density, float32
    Message m = payload(r, wire::PAYLOAD_KIND_DENSFIELD, wire::VALUE_TYPE_FLOAT32, 1);
    set_box(m.head.mutable_payload(), b);
    std::vector<float> v;
    v.reserve(std::size_t(b.cells()));
    for (int k = b.lo[2]; k <= b.hi[2]; ++k)
      for (int j = b.lo[1]; j <= b.hi[1]; ++j)
        for (int i = b.lo[0]; i <= b.hi[0]; ++i)
          v.push_back(float(1.0 + 0.08 * std::sin(0.11 * i) * std::cos(0.07 * j + 0.05 * k)));
    m.bulk.assign(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
    out.push_back(std::move(m));
  }
  {  // CellField 0, flag 0: the block's solid cells
    std::vector<std::uint8_t> cells;
    for (int k = b.lo[2]; k <= b.hi[2]; ++k)
      for (int j = b.lo[1]; j <= b.hi[1]; ++j)
        for (int i = b.lo[0]; i <= b.hi[0]; ++i) cells.push_back(solid(n, i, j, k) ? 1 : 0);
    out.push_back(mask_payload(r, wire::PAYLOAD_KIND_CELLFIELD, 0, b, cells));
  }
  {  // the free surface: the block's liquid and band masks and the band's values, as put_fill_levels
    const povstream_patch p = povstream::bench::cube_patch(f.fill, n, b);
    povstream::adaptor::SurfaceBand band;
    povstream::adaptor::classify_band(p, b, {n, n, n}, 0.5, false, band);
    out.push_back(mask_payload(r, wire::PAYLOAD_KIND_SURFACE, wire::SURFACE_PART_LIQUID, b, band.liquid));
    out.push_back(mask_payload(r, wire::PAYLOAD_KIND_SURFACE, wire::SURFACE_PART_BAND, b, band.band));
    Message v = payload(r, wire::PAYLOAD_KIND_SURFACE, wire::VALUE_TYPE_FLOAT32, 1);
    v.head.mutable_payload()->set_sub(wire::SURFACE_PART_VALUES);
    v.head.mutable_payload()->set_records(band.band_cells);
    v.bulk.resize(band.band_cells * sizeof(float));
    povstream::adaptor::gather_band_values(p, b, band.band, v.bulk.data());
    out.push_back(std::move(v));
  }
  {  // the objects in the block
    std::vector<std::array<double, rec::kDoubles>> mine;
    for (const auto& o : f.objects)
      if (bl.owner(o[rec::kPosition], o[rec::kPosition + 1], o[rec::kPosition + 2]) == r) mine.push_back(o);
    if (!mine.empty()) {
      Message m = payload(r, wire::PAYLOAD_KIND_OBJECTS, wire::VALUE_TYPE_FLOAT64, int(rec::kDoubles));
      m.head.mutable_payload()->set_records(mine.size());
      m.bulk.assign(reinterpret_cast<const char*>(mine.data()), mine.size() * sizeof(mine[0]));
      out.push_back(std::move(m));
    }
  }
  return out;
}

wire::Header base(std::uint64_t run, int rank) {
  wire::Header h;
  h.set_version(wire::VERSION_CURRENT);
  h.set_run_id(run);
  h.set_rank(std::uint32_t(rank));
  return h;
}

// ---- one process's ingest of its share ----------------------------------------------------------------

struct IngestTime {
  double wall = 0, cpu = 0;
};

// The share's ranks of one run (R ranks, `run` its id) and this process's Ingest over an inproc ROUTER.
class ShareIngest {
 public:
  ShareIngest(zmq::context_t& ctx, const Fields& f, int ranks, std::uint64_t run, int process, int processes)
      : router_(ctx, zmq::socket_type::router), dealer_(ctx, zmq::socket_type::dealer), run_(run) {
    const std::string endpoint = "inproc://bench-cluster-" + std::to_string(run);
    router_.set(zmq::sockopt::rcvhwm, 0);  // a whole share's frame is queued before it is read
    router_.bind(endpoint);
    dealer_.set(zmq::sockopt::sndhwm, 0);
    dealer_.set(zmq::sockopt::linger, 0);
    dealer_.connect(endpoint);
    Blocks bl{f.n, int(std::lround(std::cbrt(double(ranks))))};
    if (bl.b * bl.b * bl.b != ranks || f.n % bl.b != 0)
      throw std::invalid_argument("--ranks must be a cube whose side divides --n: " + std::to_string(ranks));
    lo_ = cluster::share_begin(process, ranks, processes);
    hi_ = cluster::share_begin(process + 1, ranks, processes);
    for (int r = lo_; r < hi_; ++r) {
      messages_.push_back(rank_messages(f, bl, r));
      for (const Message& m : messages_.back()) {
        bytes_ += m.bulk.size();
        kind_bytes_[int(m.head.payload().kind())] += m.bulk.size();
      }
    }
    server::IngestOptions o;
    o.max_pending = 4;
    o.process = process;
    if (processes > 1)
      for (int q = 0; q < processes; ++q) o.endpoints.push_back("inproc://process-" + std::to_string(q));
    ingest_ = std::make_unique<server::Ingest>(
        router_, o, [this](const std::string& why) { rejected_.push_back(why); },
        [this](std::shared_ptr<const server::RunConfig> run, server::CompleteFrame frame) {
          run_config_ = std::move(run);
          delivered_ = std::move(frame);
        });
    // Rank 0's Config reaches process 0; the others adopt it (server process 0 sends it to them).
    wire::Header c = base(run, 0);
    auto* cfg = c.mutable_config();
    cfg->set_parameter_path("bench_cluster.prm");
    cfg->set_parameter_text(kParameters);
    for (int a = 0; a < 3; ++a) cfg->add_domain(f.n);
    cfg->set_dx(1);
    cfg->set_config_digest(kDigest);
    if (process != 0) ingest_->adopt_config(c, std::uint32_t(ranks));
    for (int r = lo_; r < hi_; ++r) {
      wire::Header h = base(run, r);
      h.mutable_hello()->set_size(std::uint32_t(ranks));
      h.mutable_hello()->set_config_digest(kDigest);
      send(h);
      if (r == 0) send(c);
    }
    for (std::size_t i = 0; i < std::size_t(hi_ - lo_) + (lo_ == 0 ? 1 : 0); ++i) read_one();
    if (!rejected_.empty()) throw std::runtime_error("ingest refused the set-up: " + rejected_.front());
  }

  // Queues the share's messages of `frame`, then reads and handles them until the frame is delivered.
  server::CompleteFrame frame(std::uint64_t frame, IngestTime& t) {
    for (int r = lo_; r < hi_; ++r) {
      auto& list = messages_[std::size_t(r - lo_)];
      for (Message& m : list) {
        m.head.set_run_id(run_);
        m.head.mutable_payload()->set_frame(frame);
        send(m.head, &m.bulk);
      }
      wire::Header e = base(run_, r);
      auto* eof = e.mutable_end_of_frame();
      eof->set_frame(frame);
      eof->set_step(std::int64_t(frame));
      eof->set_messages(std::uint32_t(list.size()));
      eof->set_config_digest(kDigest);
      send(e);
    }
    delivered_.reset();
    const double c0 = thread_cpu();
    const auto t0 = Clock::now();
    while (!delivered_) read_one();
    t.wall = seconds(t0, Clock::now());
    t.cpu = thread_cpu() - c0;
    if (!rejected_.empty()) throw std::runtime_error("ingest refused a message: " + rejected_.front());
    if (!delivered_->complete) throw std::runtime_error("frame " + std::to_string(frame) + " delivered incomplete");
    return std::move(*delivered_);
  }

  std::shared_ptr<const server::RunConfig> run() const { return run_config_; }
  std::uint64_t bytes() const { return bytes_; }  // the share's bulk bytes per frame
  const std::map<int, std::uint64_t>& kind_bytes() const { return kind_bytes_; }
  int ranks() const { return hi_ - lo_; }

 private:
  void send(const wire::Header& h, const std::string* bulk = nullptr) {
    const std::string head = h.SerializeAsString();
    dealer_.send(zmq::buffer(head), bulk ? zmq::send_flags::sndmore : zmq::send_flags::none);
    if (bulk) {  // a payload has its bulk part, empty or not
      zmq::message_t body(const_cast<char*>(bulk->data()), bulk->size(), nullptr, nullptr);  // zero-copy
      dealer_.send(body, zmq::send_flags::none);
    }
  }
  void read_one() {
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(router_, std::back_inserter(parts))) throw std::runtime_error("no message");
    ingest_->handle(parts);
  }

  zmq::socket_t router_, dealer_;
  std::uint64_t run_;
  int lo_ = 0, hi_ = 0;
  std::vector<std::vector<Message>> messages_;  // by rank of the share
  std::uint64_t bytes_ = 0;
  std::map<int, std::uint64_t> kind_bytes_;
  std::unique_ptr<server::Ingest> ingest_;
  std::vector<std::string> rejected_;
  std::optional<server::CompleteFrame> delivered_;
  std::shared_ptr<const server::RunConfig> run_config_;
};

// ---- the stages, timed ----------------------------------------------------------------------------------

struct StageTime {
  double wall = 0, end = 0;  // end: CLOCK_MONOTONIC seconds when its write() returned
  std::uint64_t sent = 0;
};

struct Timings {
  std::mutex m;
  std::map<std::uint64_t, std::map<int, StageTime>> by_frame;  // frame -> kind -> its write
  std::map<std::uint64_t, double> committed;                   // frame -> commit done (process 0)
  std::map<std::uint64_t, server::WrittenFrame> written;       // frame -> what process 0 committed
};

// A stage as the pipeline runs it, its write() timed.
class TimedStage final : public server::Stage {
 public:
  TimedStage(std::unique_ptr<server::Stage> s, Timings& t) : s_(std::move(s)), t_(t) {}
  server::PayloadKind kind() const override { return s_->kind(); }
  std::string globals_section(const server::RunConfig& run) const override { return s_->globals_section(run); }
  std::vector<server::SceneFile> static_files(const server::RunConfig& run) const override {
    return s_->static_files(run);
  }
  void write(const server::RunConfig& run, const server::CompleteFrame& frame, const std::string& out_dir,
             server::WrittenFrame& out) const override {
    const std::uint64_t sent0 = frame.processes().bytes_sent();
    const auto t0 = Clock::now();
    s_->write(run, frame, out_dir, out);
    const auto t1 = Clock::now();
    const std::uint64_t sent = frame.processes().bytes_sent() - sent0;
    std::lock_guard<std::mutex> lock(t_.m);
    t_.by_frame[frame.frame][int(kind())] = StageTime{seconds(t0, t1), mono(t1), sent};
  }
  void commit(const server::RunConfig& run, server::WrittenFrame& out) override { s_->commit(run, out); }

 private:
  std::unique_ptr<server::Stage> s_;
  Timings& t_;
};

// ---- gathering to process 0 and the JSON ----------------------------------------------------------------

// Every process's `v` on process 0, by process.
std::vector<std::vector<double>> gather(const std::vector<double>& v) {
  int k = 1, me = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &k);
  MPI_Comm_rank(MPI_COMM_WORLD, &me);
  const int n = int(v.size());
  std::vector<double> all(me == 0 ? std::size_t(n) * k : 0);
  MPI_Gather(v.data(), n, MPI_DOUBLE, all.data(), n, MPI_DOUBLE, 0, MPI_COMM_WORLD);
  std::vector<std::vector<double>> out;
  for (int q = 0; me == 0 && q < k; ++q) out.emplace_back(all.begin() + std::ptrdiff_t(q) * n, all.begin() + std::ptrdiff_t(q + 1) * n);
  return out;
}

std::string json(const std::vector<double>& v) {
  std::ostringstream s;
  s.precision(9);
  s << "[";
  for (std::size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i];
  return s.str() + "]";
}
std::string json(const std::vector<std::vector<double>>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + json(v[i]);
  return s + "]";
}

struct Args {
  int n = 128, ranks = 64, frames = 8, warmup = 2;
  std::vector<int> ingest_ranks{8, 512};
  std::string out = "/tmp";
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (i + 1 >= argc) throw std::invalid_argument("no value for " + k);
    const std::string v = argv[++i];
    if (k == "--n") a.n = std::stoi(v);
    else if (k == "--ranks") a.ranks = std::stoi(v);
    else if (k == "--frames") a.frames = std::stoi(v);
    else if (k == "--warmup") a.warmup = std::stoi(v);
    else if (k == "--out") a.out = v;
    else if (k == "--ingest-ranks") {
      a.ingest_ranks.clear();
      std::stringstream s(v);
      for (std::string x; std::getline(s, x, ',');)
        if (!x.empty()) a.ingest_ranks.push_back(std::stoi(x));
    } else throw std::invalid_argument("unknown option " + k);
  }
  return a;
}

int run(const Args& a) {
  int me = 0, k = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &me);
  MPI_Comm_size(MPI_COMM_WORLD, &k);
  std::unique_ptr<cluster::Comm> comm = cluster::make_mpi_comm(MPI_COMM_WORLD);
  const Fields fields = make_fields(a.n);
  zmq::context_t ctx(1);
  std::ostringstream js;
  js << "{\"processes\": " << k << ", \"n\": " << a.n << ", \"ranks\": " << a.ranks << ", \"frames\": " << a.frames
     << ", \"warmup\": " << a.warmup;

  // The ingest alone, at other rank counts: each process its share, all at once.
  std::string ingest_rows;
  auto ingest_row = [&](int ranks, const ShareIngest& in, const std::vector<IngestTime>& ts) {
    std::vector<double> wall, cpu;
    for (const auto& t : ts) wall.push_back(t.wall), cpu.push_back(t.cpu);
    const auto walls = gather(wall), cpus = gather(cpu);
    const auto shares = gather({double(in.ranks()), double(in.bytes())});
    if (me != 0) return;
    std::vector<double> share_ranks, share_bytes;
    for (const auto& s : shares) share_ranks.push_back(s[0]), share_bytes.push_back(s[1]);
    ingest_rows += std::string(ingest_rows.empty() ? "" : ", ") + "{\"ranks\": " + std::to_string(ranks) +
                   ", \"share_ranks\": " + json(share_ranks) + ", \"share_bytes\": " + json(share_bytes) +
                   ", \"wall_s\": " + json(walls) + ", \"cpu_s\": " + json(cpus) + "}";
  };
  std::uint64_t run_id = 0xc1a5000000000000ull + std::uint64_t(k) * 1000;
  for (int ranks : a.ingest_ranks) {
    ShareIngest in(ctx, fields, ranks, ++run_id, me, k);
    std::vector<IngestTime> ts;
    for (int f = 0; f < a.warmup + a.frames; ++f) {
      MPI_Barrier(MPI_COMM_WORLD);
      IngestTime t;
      in.frame(std::uint64_t(f), t);
      if (f >= a.warmup) ts.push_back(t);
    }
    ingest_row(ranks, in, ts);
  }

  // The pipeline: R ranks, ingested, written by every process, committed by process 0.
  std::string dir;
  if (me == 0) {
    dir = (fs::path(a.out) / ("povstream-bench-cluster-" + std::to_string(::getpid()))).string();
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  {
    const cluster::Bytes b = comm->broadcast(cluster::Bytes(dir.begin(), dir.end()), 0);
    dir.assign(b.begin(), b.end());
  }
  ShareIngest in(ctx, fields, a.ranks, ++run_id, me, k);
  Timings timings;
  std::vector<std::unique_ptr<server::Stage>> stages;
  for (auto& s : server::default_stages()) stages.push_back(std::make_unique<TimedStage>(std::move(s), timings));
  server::PipelineOptions po;
  po.out = dir;
  po.writers = 1;
  po.run_id = run_id;
  po.cluster = k > 1;  // one process is today's server: no Comm, no gather
  po.process = me;
  po.on_commit = [&](const server::RunConfig&, const server::WrittenFrame& w) {
    const double t = mono(Clock::now());
    std::lock_guard<std::mutex> lock(timings.m);
    timings.committed[w.frame] = t;
    timings.written[w.frame] = w;
  };
  std::vector<IngestTime> its;
  std::vector<double> sent, shared, crc;
  {
    server::FramePipeline pipeline(po, nullptr, std::move(stages));
    for (int f = 0; f < a.warmup + a.frames; ++f) {
      MPI_Barrier(MPI_COMM_WORLD);
      IngestTime t;
      server::CompleteFrame cf = in.frame(std::uint64_t(f), t);
      if (k > 1) cf.comm = comm.get();
      const std::uint64_t sent0 = comm->bytes_sent(), shared0 = comm->bytes_written();
      if (!pipeline.enqueue(in.run(), std::move(cf))) throw std::runtime_error("frame not taken");
      const auto t0 = Clock::now();
      // Process 0 counts a frame written just before its commit hook runs: wait for the hook.
      const auto done = [&] {
        if (pipeline.written() < std::uint64_t(f + 1)) return false;
        std::lock_guard<std::mutex> lock(timings.m);
        return me != 0 || timings.committed.count(std::uint64_t(f)) > 0;
      };
      while (!done()) {
        if (pipeline.failed() || seconds(t0, Clock::now()) > 300)
          throw std::runtime_error("frame " + std::to_string(f) + " was not written");
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
      if (f < a.warmup) continue;
      its.push_back(t);
      sent.push_back(double(comm->bytes_sent() - sent0));
      shared.push_back(double(comm->bytes_written() - shared0));
      if (me == 0) {  // what the commit's read-back of process 0's files costs, read again here
        std::lock_guard<std::mutex> lock(timings.m);
        const server::WrittenFrame& w = timings.written.at(std::uint64_t(f));
        const auto c0 = Clock::now();
        for (const auto& file : w.files)
          if (!w.checksums.count(file)) server::file_crc32(dir + "/" + file);
        crc.push_back(seconds(c0, Clock::now()));
      }
    }
    pipeline.close();
  }
  ingest_row(a.ranks, in, its);

  // Per frame: every stage's wall and bytes sent, and when this process's last write ended.
  std::vector<int> kinds;
  for (const auto& [kind, t] : timings.by_frame.begin()->second) kinds.push_back(kind);
  std::vector<double> per;  // frame-major: for each kind wall, sent; then the end of the last write
  for (int f = a.warmup; f < a.warmup + a.frames; ++f) {
    const auto& m = timings.by_frame.at(std::uint64_t(f));
    double end = 0;
    for (int kind : kinds) {
      const StageTime& s = m.at(kind);
      per.push_back(s.wall);
      per.push_back(double(s.sent));
      end = std::max(end, s.end);
    }
    per.push_back(end);
  }
  const auto all = gather(per), sents = gather(sent), shareds = gather(shared);
  const auto kb = gather({double(in.kind_bytes().count(1) ? in.kind_bytes().at(1) : 0),
                          double(in.kind_bytes().count(2) ? in.kind_bytes().at(2) : 0),
                          double(in.kind_bytes().count(3) ? in.kind_bytes().at(3) : 0),
                          double(in.kind_bytes().count(4) ? in.kind_bytes().at(4) : 0)});
  if (me == 0) {
    const std::size_t stride = 2 * kinds.size() + 1;
    js << ", \"ingest\": [" << ingest_rows << "]";
    std::vector<double> publish, files_bytes, files;
    for (int f = 0; f < a.frames; ++f) {
      double last = 0;
      for (const auto& p : all) last = std::max(last, p[std::size_t(f) * stride + stride - 1]);
      publish.push_back(timings.committed.at(std::uint64_t(a.warmup + f)) - last);
      const server::WrittenFrame& w = timings.written.at(std::uint64_t(a.warmup + f));
      files_bytes.push_back(double(w.bytes));
      files.push_back(double(w.files.size()));
    }
    js << ", \"publish_s\": " << json(publish) << ", \"crc_s\": " << json(crc)
       << ", \"files_bytes\": " << json(files_bytes) << ", \"files\": " << json(files)
       << ", \"sent_bytes\": " << json(sents) << ", \"shared_file_bytes\": " << json(shareds);
    js << ", \"stages\": {";
    for (std::size_t i = 0; i < kinds.size(); ++i) {
      std::vector<std::vector<double>> wall, bytes;  // by process, by frame
      for (const auto& p : all) {
        wall.emplace_back(), bytes.emplace_back();
        for (int f = 0; f < a.frames; ++f) {
          wall.back().push_back(p[std::size_t(f) * stride + 2 * i]);
          bytes.back().push_back(p[std::size_t(f) * stride + 2 * i + 1]);
        }
      }
      js << (i ? ", " : "") << "\"" << server::kind_name(server::PayloadKind(kinds[i])) << "\": {\"wall_s\": "
         << json(wall) << ", \"sent_bytes\": " << json(bytes) << "}";
    }
    js << "}, \"kind_bytes\": {";
    const char* names[] = {"DensField", "CellField", "Objects", "Surface"};
    for (int i = 0; i < 4; ++i) {
      double sum = 0;
      for (const auto& p : kb) sum += p[std::size_t(i)];
      js << (i ? ", " : "") << "\"" << names[i] << "\": " << std::uint64_t(sum);
    }
    js << "}}";
    std::printf("%s\n", js.str().c_str());
    std::fflush(stdout);
    fs::remove_all(dir);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_MULTIPLE, &provided);
  spdlog::set_level(spdlog::level::warn);
  int rc = 0;
  try {
    if (provided < MPI_THREAD_MULTIPLE) throw std::runtime_error("MPI_THREAD_MULTIPLE is not provided");
    rc = run(parse(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_cluster: %s\n", e.what());
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  MPI_Finalize();
  return rc;
}
