// The adaptor's orchestration: open (collective), frames, close. Everything on the solver's thread is
// bounded: extraction of the needed cells, a zero-copy hand-over to ZeroMQ, counters.
#include "povstream/adaptor.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "extract.hpp"
#include "log.hpp"
#include "povstream/config/parameter_file.hpp"
#include "povstream/config/povray_config.hpp"
#include "resources.hpp"
#include "sender.hpp"
#include "wire.hpp"

namespace povstream {

using namespace std::chrono;

namespace {
std::string format_mb(double mb) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", mb);
  return buf;
}
}  // namespace

class Adaptor::Impl {
 public:
  Impl(const AdaptorOptions& o, std::unique_ptr<adaptor::Comm> comm, config::PovrayConfig cfg,
       std::string endpoint, const wire::Header& config_msg)
      : options_(o),
        comm_(std::move(comm)),
        rank_(comm_->rank()),
        cfg_(std::move(cfg)),
        endpoint_(std::move(endpoint)),
        run_id_(config_msg.run_id()),
        digest_(config_msg.config().config_digest()),
        sender_(endpoint_, static_cast<std::size_t>(cfg_.queue_mb * 1024.0 * 1024.0)) {
    wire::Header hello = adaptor::make_header(run_id_, rank_);
    auto* h = hello.mutable_hello();
    h->set_size(static_cast<std::uint32_t>(comm_->size()));
    char host[256] = {0};
    gethostname(host, sizeof host - 1);
    h->set_host(host);
    h->set_pid(static_cast<std::uint32_t>(getpid()));
    h->set_config_digest(digest_);
    sender_.send(adaptor::serialize(hello, sender_));
    if (rank_ == 0) sender_.send(adaptor::serialize(config_msg, sender_));
  }

  bool needs_field(std::string_view f) const {
    for (const auto& d : cfg_.densfields)
      if (d.field == f) return true;
    return false;
  }

  bool begin_frame(std::int64_t step) {
    const Busy busy(stats_.seconds);
    if (in_frame_)
      throw error("begin_frame(" + std::to_string(step) + ") while frame " + std::to_string(frame_) +
                  " is open: call end_frame first");
    if (step % cfg_.spacing != 0) return false;
    in_frame_ = true;
    frame_ = next_frame_++;
    step_ = step;
    frame_dropped_ = false;
    patches_sent_ = 0;
    patch_numbers_.assign(cfg_.densfields.size(), 0);
    ++stats_.frames_produced;
    return true;
  }

  void put_field(std::string_view field, const povstream_patch& p) {
    const Busy busy(stats_.seconds);
    if (!in_frame_)
      throw error("put_field('" + std::string(field) + "') outside a frame: call begin_frame first");
    const config::CellBox block = validate(field, p);
    for (const auto& df : cfg_.densfields) {
      if (df.field != field) continue;
      const config::CellBox box = df.box.intersect(block);
      if (box.empty()) continue;
      // Patch numbers count every intersecting block, sent or not, so they stay stable over frames.
      const std::uint32_t patch = patch_numbers_[df.id]++;
      if (frame_dropped_) continue;
      const std::size_t bytes = static_cast<std::size_t>(box.cells()) * adaptor::value_size(p.type);
      if (!reserve(bytes)) {
        drop(bytes > sender_.max_in_flight()
                 ? "a patch of " + std::to_string(bytes) +
                       " bytes is larger than the whole queue (queue_mb " + format_mb(cfg_.queue_mb) +
                       "): raise queue_mb"
                 : "queue full: " + std::to_string(sender_.in_flight()) + " bytes in flight, " +
                       std::to_string(bytes) + " more do not fit under queue_mb " + format_mb(cfg_.queue_mb));
        continue;
      }
      adaptor::Bulk bulk = sender_.allocate(bytes);
      adaptor::extract(p, box, bulk.data());
      wire::Header& h = patch_header_;
      auto* fp = h.mutable_patch();
      fp->set_frame(frame_);
      fp->set_densfield(static_cast<std::uint32_t>(df.id));
      fp->set_patch(patch);
      auto* b = fp->mutable_box();
      b->set_xlo(box.lo[0]), b->set_ylo(box.lo[1]), b->set_zlo(box.lo[2]);
      b->set_xhi(box.hi[0]), b->set_yhi(box.hi[1]), b->set_zhi(box.hi[2]);
      fp->set_type(p.type == POVSTREAM_FLOAT64 ? wire::VALUE_TYPE_FLOAT64 : wire::VALUE_TYPE_FLOAT32);
      fp->set_field(df.field);
      sender_.send(adaptor::serialize(h, sender_), std::move(bulk));
      ++patches_sent_;
      stats_.bytes_sent += bytes;
    }
  }

  FrameStatus end_frame(FrameStats* out) {
    FrameStatus status;
    {
      const Busy busy(stats_.seconds);
      status = finish_frame();
    }
    if (out) *out = stats();  // after the clock stopped, so the caller sees this frame's time too
    return status;
  }

  FrameStatus finish_frame() {
    if (!in_frame_) throw error("end_frame outside a frame: call begin_frame first");
    in_frame_ = false;
    wire::Header& h = end_header_;
    auto* e = h.mutable_end_of_frame();
    e->set_frame(frame_);
    e->set_step(step_);
    e->set_patches(patches_sent_);
    e->set_config_digest(digest_);
    // The end-of-frame is tiny and not held to the byte bound: the server must hear about every frame,
    // dropped ones included, so it never waits for a frame that cannot complete.
    e->set_dropped(frame_dropped_);
    e->set_frames_dropped(stats_.frames_dropped);
    sender_.send(adaptor::serialize(h, sender_));
    if (!frame_dropped_) ++stats_.frames_sent;
    report_refused();
    return frame_dropped_ ? FrameStatus::Dropped : FrameStatus::Ok;
  }

  FrameStats stats() const {
    FrameStats s = stats_;
    s.frame = frame_;
    s.dropped = frame_dropped_ ? 1 : 0;
    s.bytes_in_flight = sender_.in_flight();
    return s;
  }

  void close() {
    if (closed_) return;
    closed_ = true;
    if (in_frame_) end_frame(nullptr);
    const double lifetime = duration<double>(steady_clock::now() - opened_).count();
    wire::Header h = adaptor::make_header(run_id_, rank_);
    auto* b = h.mutable_bye();
    b->set_frames_produced(stats_.frames_produced);
    b->set_frames_sent(stats_.frames_sent);
    b->set_frames_dropped(stats_.frames_dropped);
    sender_.send(adaptor::serialize(h, sender_));
    const auto total = milliseconds(static_cast<long long>(cfg_.close_timeout_s * 1000));
    const std::size_t queued = sender_.in_flight();
    const bool drained = sender_.flush_and_close(total, std::min(total, milliseconds(1000)));
    report_refused();
    const std::string counts = "closed: " + std::to_string(stats_.frames_produced) + " frames produced, " +
                               std::to_string(stats_.frames_sent) + " queued for the server, " +
                               std::to_string(stats_.frames_dropped) + " dropped";
    if (stats_.frames_dropped > 0 || !drained)
      adaptor::log_warning(rank_,
                           counts + (drained ? ""
                                             : "; gave up with " + std::to_string(queued) +
                                                   " bytes undelivered (no server, or it stopped reading)"));
    else if (rank_ == 0)  // one line per run, not one per rank
      adaptor::log_info(rank_, counts + "; " + cost_summary(lifetime));
  }

  const std::string& endpoint() const { return endpoint_; }
  int rank() const { return rank_; }

 private:
  AdaptorError error(const std::string& what) const { return AdaptorError(adaptor::tag(rank_) + " " + what); }

  // Adds the wall time of one adaptor call to `total` (seconds): what the solver pays, reported in the
  // frame statistics and at close. Two clock reads per call (~20 ns each, vDSO).
  struct Busy {
    double& total;
    steady_clock::time_point t0 = steady_clock::now();
    explicit Busy(double& t) : total(t) {}
    ~Busy() { total += duration<double>(steady_clock::now() - t0).count(); }
  };

  // "0.41 ms per frame in the adaptor's calls, 0.03 % of the 29.1 s since open"
  std::string cost_summary(double lifetime) const {
    char buf[160];
    const double per_frame = stats_.frames_produced ? stats_.seconds / stats_.frames_produced : 0.0;
    std::snprintf(buf, sizeof buf,
                  "%.3g ms per frame in the adaptor's calls, %.2g %% of the %.3g s since open",
                  1e3 * per_frame, lifetime > 0 ? 100.0 * stats_.seconds / lifetime : 0.0, lifetime);
    return buf;
  }

  config::CellBox validate(std::string_view field, const povstream_patch& p) const {
    // Built only on failure: this runs for every patch of every frame.
    auto fail = [&](const std::string& why) {
      return error("put_field('" + std::string(field) + "'): " + why);
    };
    if (!p.data) throw fail("data is NULL");
    if (p.type != POVSTREAM_FLOAT32 && p.type != POVSTREAM_FLOAT64) throw fail("unknown value type");
    if (p.components != 1 && p.components != 3)
      throw fail("components must be 1 or 3, got " + std::to_string(p.components));
    if (p.ghost < 0) throw fail("negative ghost layers");
    config::CellBox b;
    for (int a = 0; a < 3; ++a) {
      b.lo[a] = p.lo[a];
      b.hi[a] = p.hi[a];
      if (p.lo[a] < 1 || p.hi[a] > options_.domain[a] || p.lo[a] > p.hi[a])
        throw fail("block " + b.str() + " is not inside the domain <1,1,1> to <" +
                   std::to_string(options_.domain[0]) + "," + std::to_string(options_.domain[1]) + "," +
                   std::to_string(options_.domain[2]) + ">");
    }
    if (p.stride_x == 0 || p.stride_y == 0 || p.stride_z == 0 || (p.components == 3 && p.stride_c == 0))
      throw fail("a stride is 0");
    return b;
  }

  // ZeroMQ refuses messages only at its message high-water mark (no server for ~100000 frames); the
  // frames they belonged to never complete on the server. Said when the count reaches a power of two.
  void report_refused() {
    const std::uint64_t n = sender_.refused();
    if (n == refused_reported_) return;
    refused_reported_ = n;
    if ((n & (n - 1)) == 0)
      adaptor::log_warning(
          rank_, std::to_string(n) + " messages refused by ZeroMQ (high-water mark: no server reading)");
  }

  bool reserve(std::size_t bytes) {
    const auto wait = cfg_.queue_policy == config::QueuePolicy::Block
                          ? milliseconds(static_cast<long long>(cfg_.block_timeout_s * 1000))
                          : milliseconds(0);
    return sender_.reserve(bytes, wait);
  }

  void drop(const std::string& why) {
    if (frame_dropped_) return;
    frame_dropped_ = true;
    const std::uint64_t n = ++stats_.frames_dropped;
    // First drop, then every power of two: visible without flooding the solver's log.
    if ((n & (n - 1)) == 0)
      adaptor::log_warning(rank_, "frame " + std::to_string(frame_) + " (step " + std::to_string(step_) +
                                      ") dropped: " + why + "; " + std::to_string(n) + " dropped so far");
  }

  AdaptorOptions options_;
  std::unique_ptr<adaptor::Comm> comm_;
  int rank_;
  config::PovrayConfig cfg_;
  std::string endpoint_;
  std::uint64_t run_id_;
  std::uint64_t digest_;
  adaptor::Sender sender_;

  bool in_frame_ = false, frame_dropped_ = false, closed_ = false;
  std::uint64_t frame_ = 0, next_frame_ = 0;
  std::int64_t step_ = 0;
  std::uint32_t patches_sent_ = 0;
  std::uint64_t refused_reported_ = 0;
  // Reused for every patch and end of frame: refilling a message keeps its allocations.
  wire::Header patch_header_ = adaptor::make_header(run_id_, rank_);
  wire::Header end_header_ = adaptor::make_header(run_id_, rank_);
  std::vector<std::uint32_t> patch_numbers_;
  FrameStats stats_{};
  steady_clock::time_point opened_ = steady_clock::now();
};

namespace {

std::string choose_endpoint(const AdaptorOptions& o, const config::PovrayConfig& cfg) {
  if (!o.endpoint.empty()) return o.endpoint;
  if (const char* env = std::getenv("POVSTREAM_ENDPOINT"); env && *env) return env;
  return cfg.server;
}

std::uint64_t new_run_id() {
  std::random_device rd;
  std::uint64_t id = (std::uint64_t(rd()) << 32) ^ rd();
  return id ^ std::uint64_t(steady_clock::now().time_since_epoch().count());
}

// Rank 0 does what may fail on the file system; every rank learns the outcome, so all ranks fail alike.
std::string bcast_status(adaptor::Comm& comm, std::string status) {
  comm.broadcast(status, 0);
  return status;
}

}  // namespace

std::unique_ptr<Adaptor> Adaptor::open(const AdaptorOptions& o, std::unique_ptr<adaptor::Comm> comm) {
  if (!comm) throw AdaptorError("[povstream adaptor] open: no communicator");
  const int rank = comm->rank();
  auto fail = [&](const std::string& why) { return AdaptorError(adaptor::tag(rank) + " " + why); };
  for (int a = 0; a < 3; ++a)
    if (o.domain[a] <= 0) throw fail("open: domain must be positive in x, y and z");
  if (!(o.dx > 0)) throw fail("open: dx must be positive");

  std::string text, status;
  if (rank == 0) {
    try {
      text = adaptor::read_file(o.parameter_file);
    } catch (const std::exception& e) {
      status = std::string("open: parameter file: ") + e.what();
    }
  }
  if (!(status = bcast_status(*comm, status)).empty()) throw fail(status);
  comm->broadcast(text, 0);

  config::PovrayConfig cfg;
  try {
    config::Domain domain;
    domain.cells = o.domain;
    domain.dx = o.dx;
    cfg = config::load_povray(config::ParameterFile::parse(text, o.parameter_file), domain);
  } catch (const config::ConfigError& e) {
    throw fail(e.what());
  }
  const std::string endpoint = choose_endpoint(o, cfg);
  if (endpoint.empty())
    throw fail(
        "open: no server endpoint: pass one to open, set POVSTREAM_ENDPOINT, or add `server "
        "tcp://HOST:PORT;` "
        "to the povray block of " +
        o.parameter_file);

  // Rank 0 assembles the Config message (parameter text, resources, digest, run id) and shares it.
  std::string blob;
  status.clear();
  if (rank == 0) {
    try {
      wire::Header h = adaptor::make_header(new_run_id(), 0);
      auto* c = h.mutable_config();
      c->set_parameter_path(o.parameter_file);
      c->set_parameter_text(text);
      for (int a = 0; a < 3; ++a) c->add_domain(o.domain[a]);
      c->set_dx(o.dx);
      std::uint64_t digest = adaptor::fnv1a(text);
      for (auto& r : adaptor::read_resources(cfg, o.parameter_file)) {
        digest = adaptor::fnv1a(r.content(), digest);
        *c->add_resources() = std::move(r);
      }
      c->set_config_digest(digest);
      blob = h.SerializeAsString();
    } catch (const std::exception& e) {
      status = e.what();
    }
  }
  if (!(status = bcast_status(*comm, status)).empty()) throw fail(status);
  comm->broadcast(blob, 0);
  wire::Header config_msg;
  config_msg.ParseFromString(blob);

  try {
    return std::unique_ptr<Adaptor>(
        new Adaptor(std::make_unique<Impl>(o, std::move(comm), std::move(cfg), endpoint, config_msg)));
  } catch (const zmq::error_t& e) {
    throw fail("open: cannot connect to '" + endpoint + "': " + e.what());
  }
}

Adaptor::Adaptor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Adaptor::~Adaptor() {
  if (impl_) impl_->close();
}
bool Adaptor::needs_field(std::string_view f) const {
  return impl_->needs_field(f);
}
bool Adaptor::begin_frame(std::int64_t step) {
  return impl_->begin_frame(step);
}
void Adaptor::put_field(std::string_view f, const povstream_patch& p) {
  impl_->put_field(f, p);
}
FrameStatus Adaptor::end_frame(FrameStats* s) {
  return impl_->end_frame(s);
}
FrameStats Adaptor::stats() const {
  return impl_->stats();
}
void Adaptor::close() {
  impl_->close();
}
const std::string& Adaptor::endpoint() const {
  return impl_->endpoint();
}
int Adaptor::rank() const {
  return impl_->rank();
}

}  // namespace povstream
