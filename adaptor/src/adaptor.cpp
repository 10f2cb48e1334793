// The adaptor's orchestration: open (collective), Hello and Config, routing calls to the frame handling
// (frames.hpp) and the producers (densfield.hpp, cellfield.hpp, objects.hpp), Bye and the close report.
// Everything on the solver's thread is bounded: extraction of the needed cells, a zero-copy hand-over to
// ZeroMQ, counters.
#include "povstream/adaptor.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <random>

#include "cellfield.hpp"
#include "delivery.hpp"
#include "densfield.hpp"
#include "frames.hpp"
#include "log.hpp"
#include "objects.hpp"
#include "patch.hpp"
#include "povstream/config/endpoint.hpp"
#include "povstream/config/parameter_file.hpp"
#include "povstream/config/povray_config.hpp"
#include "resources.hpp"
#include "security.hpp"
#include "sender.hpp"
#include "surface.hpp"
#include "vectorfield.hpp"
#include "wire.hpp"

namespace povstream {

using namespace std::chrono;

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
        delivery_(run_id_, rank_, [this](const std::string& to) { return sender_.redirect(to); }),
        sender_(
            endpoint_, static_cast<std::size_t>(cfg_.queue_mb * 1024.0 * 1024.0),
            [this](const std::uint8_t* data, std::size_t size) { delivery_.on_message(data, size); },
            adaptor::curve_setup(cfg_, o.parameter_file, rank_), keepalive(cfg_, run_id_, rank_),
            [rank = rank_](const std::string& why) {
              adaptor::log_warning(rank, "the server's redirect is not followed: " + why);
            }),
        frames_(cfg_, sender_, delivery_, run_id_, rank_, digest_),
        densfields_(cfg_.densfields),
        cellfields_(cfg_.cellfields, rank_),
        objects_(rank_),
        surface_(cfg_.freesurface, options_.domain),
        vectorfields_(cfg_.vectorfields, rank_),
        hello_(adaptor::make_header(run_id_, rank_)) {
    auto* h = hello_.mutable_hello();
    h->set_size(static_cast<std::uint32_t>(comm_->size()));
    char host[256] = {0};
    gethostname(host, sizeof host - 1);
    h->set_host(host);
    h->set_pid(static_cast<std::uint32_t>(getpid()));
    h->set_config_digest(digest_);
    sender_.send_hello(adaptor::serialize(hello_, sender_));
    if (rank_ == 0) {
      config_msg_ = config_msg;  // kept to be sent again to a server that lost it
      sender_.send(adaptor::serialize(config_msg_, sender_));
    }
  }

  // Producers of further kinds go beside densfields_: asked here, fed by put_field or calls of their own.
  bool needs_field(std::string_view f) const {
    return densfields_.needs(f) || cellfields_.needs(f) || vectorfields_.needs(f);
  }

  bool begin_frame(std::int64_t step) {
    const Busy busy(frames_.seconds());
    if (!frames_.open()) resync_if_asked();
    return frames_.begin(step);
  }

  void put_field(std::string_view field, const povstream_patch& p) {
    const Busy busy(frames_.seconds());
    if (!frames_.open())
      throw error("put_field('" + std::string(field) + "') outside a frame: call begin_frame first");
    const config::CellBox block = adaptor::validate_patch(field, p, options_.domain, rank_);
    densfields_.put(field, p, block, frames_);
    vectorfields_.put(field, p, block, frames_);
  }

  void put_flags(std::string_view field, const povstream_patch& p) {
    const Busy busy(frames_.seconds());
    if (!frames_.open())
      throw error("put_flags('" + std::string(field) + "') outside a frame: call begin_frame first");
    const config::CellBox block = adaptor::validate_flag_patch(field, p, options_.domain, rank_);
    cellfields_.put(field, p, block, frames_);
  }

  void name_flag(std::string_view field, std::string_view name, std::uint64_t bits) {
    cellfields_.name_flag(field, name, bits);
  }

  std::size_t put_objects(const povstream_object* objects, std::size_t count) {
    const Busy busy(frames_.seconds());
    if (!frames_.open()) throw error("put_objects outside a frame: call begin_frame first");
    if (!objects && count > 0)
      throw error("put_objects: objects is NULL with count " + std::to_string(count));
    return objects_.put(objects, count, frames_);
  }
  const std::string& last_objects_error() const { return objects_.error(); }

  void put_fill_levels(const povstream_patch& fill, const povstream_patch* normals) {
    const Busy busy(frames_.seconds());
    if (!frames_.open()) throw error("put_fill_levels outside a frame: call begin_frame first");
    if (!surface_.active())
      throw error(
          "put_fill_levels: the parameter file has no freesurface block (report Listing 12: "
          "`freesurface { povvistype N; smoothsurface 0.5; }`)");
    const config::CellBox block = adaptor::validate_fill_patch("fill", fill, 1, options_.domain, rank_);
    if (normals) {
      const config::CellBox nb = adaptor::validate_fill_patch("normals", *normals, 3, options_.domain, rank_);
      if (!(nb == block))
        throw error("put_fill_levels: the normals' block " + nb.str() + " is not the fill levels' " +
                    block.str());
    }
    surface_.put(fill, normals, block, frames_);
  }

  bool frame_dropped() const { return frames_.open() && frames_.dropped(); }

  FrameStatus end_frame(FrameStats* out) {
    FrameStatus status;
    {
      const Busy busy(frames_.seconds());
      status = frames_.end();
    }
    if (out) *out = stats();  // after the clock stopped, so the caller sees this frame's time too
    return status;
  }

  FrameStats stats() const {
    FrameStats s = frames_.stats();
    s.objects_rejected = objects_.rejected();
    s.reconnects = reconnects_;
    s.redirects = sender_.redirects();
    return s;
  }

  void close() {
    if (closed_) return;
    closed_ = true;
    if (frames_.open()) end_frame(nullptr);
    resync_if_asked();  // a new server answers the Bye only of a rank that said Hello to it
    const double lifetime = duration<double>(steady_clock::now() - opened_).count();
    auto say_bye = [this] {
      sender_.send(adaptor::serialize(frames_.bye(), sender_), adaptor::Bulk(), /*answered=*/true);
    };
    say_bye();
    // The server's answer to Bye says it has read everything: wait for it within close_timeout, giving up
    // after a second without progress (no server, or not a povstream server: then no answer ever comes).
    // A server that restarts or replaces the old one while we wait knows the run only from a Hello on the
    // new connection: no frame follows that would say it, so close says Hello (and rank 0 its Config) and
    // Bye again, and that server can close the run.
    const auto total = milliseconds(static_cast<long long>(cfg_.close_timeout_s * 1000));
    const bool confirmed = sender_.flush_and_close(
        total, std::min(total, milliseconds(1000)), [this] { return delivery_.bye_answered(); },
        [this, &say_bye] {
          if (!resync_if_asked()) return false;
          say_bye();
          return true;
        });
    frames_.report_refused();
    report_close(confirmed, lifetime);
  }

  const std::string& endpoint() const { return endpoint_; }
  int rank() const { return rank_; }

 private:
  AdaptorError error(const std::string& what) const { return AdaptorError(adaptor::tag(rank_) + " " + what); }

  // Adds the wall time of one adaptor call to `total` (seconds): what the solver pays, reported in the
  // frame statistics and at close. Two clock reads per call (vDSO, no system call).
  struct Busy {
    double& total;
    steady_clock::time_point t0 = steady_clock::now();
    explicit Busy(double& t) : total(t) {}
    ~Busy() { total += duration<double>(steady_clock::now() - t0).count(); }
  };

  // What the courier sends when nothing else goes out, and when it calls the server gone (it says so).
  static adaptor::Sender::Keepalive keepalive(const config::PovrayConfig& cfg, std::uint64_t run_id,
                                              int rank) {
    adaptor::Sender::Keepalive k;
    k.heartbeat = milliseconds(static_cast<long long>(cfg.heartbeat_s * 1000));
    k.timeout = milliseconds(static_cast<long long>(cfg.server_timeout_s * 1000));
    wire::Header h = adaptor::make_header(run_id, rank);
    h.mutable_heartbeat();
    k.heartbeat_message = h.SerializeAsString();
    k.on_change = [rank](bool alive, const std::string& why) {
      if (alive)
        adaptor::log_info(rank, "server back: " + why);
      else
        adaptor::log_warning(rank, "server gone: " + why +
                                       "; frames are dropped once the queue is full, the rank says Hello "
                                       "again when a server answers");
    };
    return k;
  }

  // The connection was made again after it was lost, the server does not know the run, or the rank moves
  // to another server process (a server's redirect, or back to the front when the one it was sent to is
  // lost): a server that is new to this rank (or reads it on a new connection) knows it only from a Hello
  // on that connection, the run's configuration only from rank 0's Config, a CellField's mask only from a
  // whole one. Sent before the next frame's payloads; the frames before it that the server had not
  // received are lost. Returns true if it said Hello again.
  bool resync_if_asked() {
    // In this order: the courier flags a reconnection before it hands over the Acks that came on it, so a
    // request taken here comes with its reconnection, never before it (which would say Hello twice). A
    // move asked after this Hello was queued is still made at it (the courier moves at the first Hello
    // it hands to the socket), and the next one says Hello again to the same server: harmless.
    const bool asked = delivery_.take_resend();
    const bool reconnected = sender_.take_reconnected();
    const adaptor::Sender::Move move = sender_.take_move();
    if (!reconnected && !asked && move == adaptor::Sender::Move::None) return false;
    const bool redirected = move == adaptor::Sender::Move::Redirect;
    const bool back = move == adaptor::Sender::Move::Front;
    if (asked || reconnected || back) ++reconnects_;
    delivery_.said_hello_again();
    auto* h = hello_.mutable_hello();
    h->set_resent(true);
    h->set_next_frame(frames_.next_number());
    sender_.send_hello(adaptor::serialize(hello_, sender_));
    if (rank_ == 0) sender_.send(adaptor::serialize(config_msg_, sender_));
    cellfields_.resend_whole();
    const std::string said = std::string("said Hello again") + (rank_ == 0 ? " and sent the Config" : "");
    const std::string when = std::string(closed_ ? " while closing," : "") + " before frame " +
                             std::to_string(frames_.next_number());
    if (redirected && !asked && !reconnected) {
      // A redirect is the server job's plan, not a problem: not worth a line unless asked for.
      if (adaptor::debug_enabled())
        adaptor::log_debug(rank_, said + " to " + sender_.destination() + when +
                                      " (the server sent the rank there)");
      return true;
    }
    const std::string why =
        back          ? "back to the front " + endpoint_ + ": the server the rank was sent to is lost"
        : reconnected ? "the connection was made again"
        : redirected  ? "the server asked, and sent the rank to " + sender_.destination()
                      : "the server asked";
    adaptor::log_info(rank_,
                      said + when + " (" + why + "), " + std::to_string(reconnects_) + " time(s) so far");
    return true;
  }

  // One line per rank at most, and in a clean run one line per run (rank 0's).
  void report_close(bool confirmed, double lifetime) const {
    const FrameStats st = stats();
    const std::string produced = std::to_string(st.frames_produced) + " frames produced, " +
                                 std::to_string(st.frames_sent) + " sent, ",
                      delivered = std::to_string(st.frames_delivered) + " delivered",
                      dropped = std::to_string(st.frames_dropped) + " dropped";
    std::string ignored;
    if (const std::uint64_t n = delivery_.ignored())
      ignored =
          "; " + std::to_string(n) + " messages from the server ignored (" + delivery_.first_ignored() + ")";
    const std::string refused =
        sender_.handshaken()
            ? ""
            : adaptor::handshake_failure(sender_.handshake_failure(), sender_.handshake_failure_value(),
                                         adaptor::curve_configured(cfg_));
    if (!delivery_.answered() && !refused.empty()) {
      adaptor::log_warning(rank_, "the server at " + endpoint_ + " never answered: " + produced + delivered +
                                      ", " + dropped + " (" + refused + ")" + ignored);
      return;
    }
    if (!delivery_.answered()) {
      const char* seen =
          !sender_.connected() ? "no connection could be made"
          : !sender_.handshaken()
              ? (adaptor::curve_configured(cfg_)
                     ? "a connection was accepted, but not by a ZeroMQ ROUTER that completes a "
                       "CURVE handshake with this rank's keys"
                     : "a connection was accepted, but not by a ZeroMQ ROUTER that lets this rank "
                       "in: another kind of socket, or a server that requires CURVE (serve "
                       "--key), which wants server_key and client_key here")
              : "a ZeroMQ ROUTER accepted the connection but never answered";
      adaptor::log_warning(rank_, "the server at " + endpoint_ + " never answered: " + produced + delivered +
                                      ", " + dropped + " (" + seen +
                                      "; is a povstream server listening there?)" + ignored);
      return;
    }
    std::string counts = "closed: " + produced + delivered + " (acknowledged by the server), " + dropped;
    if (st.reconnects > 0)
      counts += "; said Hello again " + std::to_string(st.reconnects) + " time(s), " +
                std::to_string(delivery_.instances()) + " server instance(s)";
    const std::uint64_t unconfirmed = st.frames_produced - st.frames_delivered - st.frames_dropped;
    if (!confirmed)
      adaptor::log_warning(rank_, counts + "; the server at " + sender_.destination() +
                                      " did not confirm the rest (" + std::to_string(unconfirmed) +
                                      " frames, " + std::to_string(sender_.in_flight()) +
                                      " bytes unsent) before close gave up" + ignored);
    else if (st.frames_dropped > 0 || unconfirmed > 0 || !ignored.empty() || st.reconnects > 0)
      adaptor::log_warning(
          rank_,
          counts +
              (unconfirmed ? "; " + std::to_string(unconfirmed) + " frames the server never counted" : "") +
              ignored);
    else if (rank_ == 0)
      adaptor::log_info(rank_, counts + "; " + cost_summary(st, lifetime));
  }

  // "0.41 ms per frame in the adaptor's calls, 0.03 % of the 29.1 s since open"
  static std::string cost_summary(const FrameStats& st, double lifetime) {
    char buf[160];
    const double per_frame = st.frames_produced ? st.seconds / st.frames_produced : 0.0;
    std::snprintf(buf, sizeof buf,
                  "%.3g ms per frame in the adaptor's calls, %.2g %% of the %.3g s since open",
                  1e3 * per_frame, lifetime > 0 ? 100.0 * st.seconds / lifetime : 0.0, lifetime);
    return buf;
  }

  AdaptorOptions options_;
  std::unique_ptr<adaptor::Comm> comm_;
  int rank_;
  config::PovrayConfig cfg_;
  std::string endpoint_;
  std::uint64_t run_id_;
  std::uint64_t digest_;
  adaptor::Delivery delivery_;  // before sender_: the courier writes to it until the sender is gone
  adaptor::Sender sender_;
  adaptor::Frames frames_;
  adaptor::DensFieldProducer densfields_;
  adaptor::CellFieldProducer cellfields_;
  adaptor::ObjectProducer objects_;
  adaptor::SurfaceProducer surface_;
  adaptor::VectorFieldProducer vectorfields_;
  wire::Header hello_;       // said again (resent) after a reconnection
  wire::Header config_msg_;  // rank 0: sent again after each Hello said again
  std::uint64_t reconnects_ = 0;
  bool closed_ = false;
  steady_clock::time_point opened_ = steady_clock::now();
};

namespace {

std::string format_number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", x);
  return buf;
}

// open's argument, else $POVSTREAM_ENDPOINT, else the block's `server` (already normalized by
// load_povray). Each may be written `tcp:host:5555` as in the parameter file, or `tcp://host:5555`.
template <class Fail>
std::string choose_endpoint(const AdaptorOptions& o, const config::PovrayConfig& cfg, const Fail& fail) {
  auto normalized = [&](const std::string& value, const char* source) {
    config::Endpoint e = config::normalize_endpoint(value);
    if (!e.problem.empty())
      throw fail("open: " + e.problem + " (" + source + "): expected " + config::kEndpointForms +
                 ", or the same with '//' as in tcp://host:5555");
    return e.endpoint;
  };
  if (!o.endpoint.empty()) return normalized(o.endpoint, "the endpoint passed to open");
  if (const char* env = std::getenv("POVSTREAM_ENDPOINT"); env && *env)
    return normalized(env, "$POVSTREAM_ENDPOINT");
  return cfg.server;
}

// The solver's dx, else the one `povstream check` reads (the solver's block of the file), else 1. Both
// given: they must agree, or positions and boxes in physical units would land elsewhere than check says.
template <class Fail>
double choose_dx(const AdaptorOptions& o, const std::optional<config::Domain>& file, const Fail& fail) {
  const bool in_file = file && file->dx_where.line > 0;
  if (!o.dx) return in_file ? file->dx : 1.0;
  // Relative, and loose enough for a dx the solver holds in single precision.
  if (in_file && std::fabs(*o.dx - file->dx) > 1e-6 * std::max(*o.dx, file->dx))
    throw fail("open: dx " + format_number(*o.dx) + " (passed to open) is not the parameter file's dx " +
               format_number(file->dx) + " (" + file->dx_where.str() +
               "): pass the same, or remove one of them");
  return *o.dx;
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
  if (o.dx && !(*o.dx > 0 && std::isfinite(*o.dx)))
    throw fail("open: dx must be positive, got " + format_number(*o.dx));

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
  config::Domain domain;
  domain.cells = o.domain;
  try {
    const config::ParameterFile file = config::ParameterFile::parse(text, o.parameter_file);
    domain.dx = choose_dx(o, config::find_domain(file), fail);
    cfg = config::load_povray(file, domain);
  } catch (const config::ConfigError& e) {
    throw fail(e.what());
  }
  const std::string endpoint = choose_endpoint(o, cfg, fail);
  if (endpoint.empty())
    throw fail(
        "open: no server endpoint: pass one to open, set POVSTREAM_ENDPOINT, or add `server "
        "tcp:HOST:PORT;` "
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
      c->set_dx(domain.dx);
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
void Adaptor::put_flags(std::string_view f, const povstream_patch& p) {
  impl_->put_flags(f, p);
}
void Adaptor::name_flag(std::string_view flag_field, std::string_view name, std::uint64_t bits) {
  impl_->name_flag(flag_field, name, bits);
}
std::size_t Adaptor::put_objects(const povstream_object* objects, std::size_t count) {
  return impl_->put_objects(objects, count);
}
const std::string& Adaptor::last_objects_error() const {
  return impl_->last_objects_error();
}
void Adaptor::put_fill_levels(const povstream_patch& fill, const povstream_patch* normals) {
  impl_->put_fill_levels(fill, normals);
}
bool Adaptor::frame_dropped() const {
  return impl_->frame_dropped();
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
