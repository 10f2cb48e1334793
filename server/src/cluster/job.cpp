#include "job.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstring>
#include <stdexcept>

#include "bytes_io.hpp"

namespace povstream::server::cluster {
namespace {

enum Tag : int { kRunStart = 1, kOutcome, kOver, kDecision, kExpect, kRunDone, kStop, kStopRequest };

// A control message: its fields one after the other (bytes_io.hpp).
struct Pack {
  Bytes bytes;
  BytesWriter out{bytes};
  Pack& u64(std::uint64_t v) {
    out.put<std::uint64_t>(v);
    return *this;
  }
  Pack& i64(std::int64_t v) { return u64(static_cast<std::uint64_t>(v)); }
  Pack& str(const std::string& v) {
    out.str(v);
    return *this;
  }
  Bytes take() { return std::move(bytes); }
};

// Process 0 asks a process that has said nothing of a frame for it after this long (the frame then
// closes there by that process's own rules: its ranks' parts, its timeouts).
constexpr std::chrono::milliseconds kExpectAfter{200};
// Frames of a run this process has reported and holds until process 0 decides them, at most.
constexpr std::size_t kMaxParked = 64;

}  // namespace

Job::Job(MPI_Comm world, int slots) {
  MPI_Comm_dup(world, &control_);
  MPI_Comm_rank(control_, &rank_);
  MPI_Comm_size(control_, &size_);
  for (int i = 0; i < slots; ++i) slots_.push_back(make_mpi_comm(world));
  slot_used_.assign(static_cast<std::size_t>(slots), false);
  thread_ = std::thread([this] { loop(); });
}

Job::~Job() {
  quit_ = true;
  if (thread_.joinable()) thread_.join();
  slots_.clear();
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Comm_free(&control_);
}

std::vector<std::string> Job::exchange_endpoints(const std::string& mine) {
  Comm& c = *slots_.at(0);
  std::vector<std::string> out;
  for (const Bytes& b : c.allgather(Bytes(mine.begin(), mine.end()))) out.emplace_back(b.begin(), b.end());
  return out;
}

void Job::send(int to, int tag, Bytes bytes) {
  outbox_.push_back({to, {tag, std::move(bytes)}});  // under mutex_
}

int Job::start_run(std::uint64_t run_id, std::uint32_t ranks, const std::string& dir, bool resume,
                   const std::string& config) {
  std::lock_guard<std::mutex> lock(mutex_);
  Table& t = tables_[run_id];
  if (t.started) return t.slot;
  int slot = -1;
  for (std::size_t i = 0; i < slot_used_.size() && slot < 0; ++i)
    if (!slot_used_[i]) slot = static_cast<int>(i);
  if (slot < 0) throw std::runtime_error("more runs at once than the job has Comms for");
  slot_used_[static_cast<std::size_t>(slot)] = true;
  t.started = true;
  t.slot = slot;
  t.ranks = ranks;
  t.newest.resize(static_cast<std::size_t>(size_));
  t.over.resize(static_cast<std::size_t>(size_), false);
  Local& l = local_[run_id];
  l.ranks = ranks;
  l.slot = slot;
  const Bytes m = Pack()
                      .u64(run_id)
                      .u64(ranks)
                      .str(dir)
                      .u64(resume ? 1 : 0)
                      .str(config)
                      .u64(static_cast<std::uint64_t>(slot))
                      .take();
  for (int p = 1; p < size_; ++p) send(p, kRunStart, m);
  decide(run_id);
  return slot;
}

void Job::report(std::uint64_t run_id, std::uint64_t frame, std::int64_t step, Part part, bool complete,
                 int ranks_heard, std::optional<CompleteFrame> data) {
  std::unique_lock<std::mutex> lock(mutex_);
  Local& l = local_[run_id];
  if (part == Part::Written && data) {
    // Bounded as a pipeline's queue is: this process's ingest waits (and ZeroMQ pushes back on its ranks)
    // while as many of its frames wait for process 0's word. The frames waiting are the oldest undecided
    // ones, which every process has reported, so process 0 can decide them: the wait ends.
    while (l.parked.size() >= kMaxParked && !quit_ && !stopping_)
      handed_.wait_for(lock, std::chrono::seconds(1));
    l.parked[frame] = std::move(*data);
  }
  Outcome o;
  o.part = part;
  o.complete = complete;
  o.heard = ranks_heard;
  o.step = step;
  if (leader()) {
    leader_outcome(run_id, 0, frame, o);
  } else {
    send(0, kOutcome,
         Pack()
             .u64(run_id)
             .u64(frame)
             .i64(step)
             .u64(static_cast<std::uint64_t>(part))
             .u64(complete ? 1 : 0)
             .u64(static_cast<std::uint64_t>(ranks_heard))
             .take());
  }
}

void Job::share_over(std::uint64_t run_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (leader())
    leader_over(run_id, 0);
  else
    send(0, kOver, Pack().u64(run_id).take());
}

std::vector<JobEvent> Job::take_events() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<JobEvent> out;
  out.swap(events_);
  return out;
}

void Job::stop() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_.exchange(true)) return;
  // The frames decided so far are written everywhere; the others are not (their parts are dropped).
  for (auto& [run, t] : tables_) {
    decide(run);
    if (!t.done) finish_run(run);
  }
  for (int p = 1; p < size_; ++p) send(p, kStop, Bytes());
  events_.push_back(JobEvent{JobEvent::Type::Stop});
}

void Job::end_run(std::uint64_t run_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = tables_.find(run_id);
  if (it == tables_.end()) {
    local_[run_id].done = true;  // never started: nothing was decided, nothing to hand over
    return;
  }
  decide(run_id);
  if (!it->second.done) finish_run(run_id);
}

void Job::request_stop() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (leader()) {
    stop_requested_ = true;
    return;
  }
  send(0, kStopRequest, Bytes());
}

void Job::attach(std::uint64_t run_id, RunSink sink) {
  std::lock_guard<std::mutex> lock(mutex_);
  local_[run_id].sink = std::move(sink);  // the job's thread hands it the frames decided before
}

void Job::detach(std::uint64_t run_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  local_.erase(run_id);
  if (leader()) {
    const auto it = tables_.find(run_id);
    if (it != tables_.end()) {
      if (it->second.slot >= 0) slot_used_[static_cast<std::size_t>(it->second.slot)] = false;
      tables_.erase(it);
    }
  }
}

bool Job::run_done(std::uint64_t run_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = local_.find(run_id);
  return it != local_.end() && it->second.done;
}

bool Job::settled(std::uint64_t run_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = local_.find(run_id);
  if (it == local_.end() || it->second.done) return true;
  return stopping_.load() && it->second.held.empty() && !handing_;
}

bool Job::share_empty(const Table& t, int p) const {
  return share_begin(p, static_cast<int>(t.ranks), size_) ==
         share_begin(p + 1, static_cast<int>(t.ranks), size_);
}

void Job::leader_outcome(std::uint64_t run, int from, std::uint64_t frame, const Outcome& o) {
  Table& t = tables_[run];
  if (t.done) return;
  if (t.newest.empty()) {
    t.newest.resize(static_cast<std::size_t>(size_));
    t.over.resize(static_cast<std::size_t>(size_), false);
  }
  auto& newest = t.newest[static_cast<std::size_t>(from)];
  if (!newest || frame > *newest) newest = frame;
  // An outcome of a frame decided already (a late part) changes nothing.
  if (t.decided && frame <= *t.decided) return;
  t.frames[frame][from] = o;
  t.first_seen.try_emplace(frame, std::chrono::steady_clock::now());
  decide(run);
}

void Job::leader_over(std::uint64_t run, int from) {
  Table& t = tables_[run];
  if (t.over.empty()) {
    t.newest.resize(static_cast<std::size_t>(size_));
    t.over.resize(static_cast<std::size_t>(size_), false);
  }
  t.over[static_cast<std::size_t>(from)] = true;
  decide(run);
}

void Job::decide(std::uint64_t run) {
  Table& t = tables_[run];
  if (!t.started || t.done) return;  // frames are decided once the run's configuration is known
  const Local& l = local_[run];
  while (!t.frames.empty()) {
    const auto it = t.frames.begin();
    const std::uint64_t f = it->first;
    Decision d;
    d.frame = f;
    bool lost = false;
    std::vector<int> missing;
    for (int p = 0; p < size_; ++p) {
      if (share_empty(t, p)) continue;
      const auto o = it->second.find(p);
      if (o != it->second.end()) {
        d.step = o->second.step;
        if (o->second.part == Part::Lost) lost = true;
        if (o->second.part == Part::Empty) d.complete = false;
        if (o->second.part == Part::Written) {
          d.heard += o->second.heard;
          d.complete = d.complete && o->second.complete;
        }
        continue;
      }
      const auto& newest = t.newest[static_cast<std::size_t>(p)];
      if ((newest && *newest > f) || t.over[static_cast<std::size_t>(p)]) {
        d.complete = false;  // it has nothing of this frame: its ranks' parts never came
        continue;
      }
      missing.push_back(p);
    }
    if (!missing.empty()) {
      if (!t.expected[f] && std::chrono::steady_clock::now() - t.first_seen[f] >= kExpectAfter) {
        t.expected[f] = true;  // asked once
        for (int p : missing)
          if (p == 0)
            events_.push_back(JobEvent{JobEvent::Type::Expect, run, f});
          else
            send(p, kExpect, Pack().u64(run).u64(f).take());
      }
      return;
    }
    const bool taken = l.sink && l.sink->taken && l.sink->taken(f);
    const bool incomplete_ok = !l.sink || l.sink->write_incomplete;
    const bool writable = !l.sink || l.sink->writable;
    d.write = writable && !lost && d.heard > 0 && (d.complete || incomplete_ok) && !taken;
    if (d.write && !d.complete)
      spdlog::warn(
          "frame {} incomplete: {} of {} ranks heard by the {} server processes; written, marked incomplete",
          f, d.heard, t.ranks, size_);
    else if (!d.write && !lost && !taken && d.heard > 0)
      spdlog::warn("frame {} incomplete: {} of {} ranks; not written (--incomplete skip)", f, d.heard,
                   t.ranks);
    t.frames.erase(it);
    t.decided = f;
    t.first_seen.erase(f);
    t.expected.erase(f);
    const Bytes m = Pack()
                        .u64(run)
                        .u64(f)
                        .i64(d.step)
                        .u64(d.write ? 1 : 0)
                        .u64(d.complete ? 1 : 0)
                        .u64(static_cast<std::uint64_t>(d.heard))
                        .take();
    for (int p = 1; p < size_; ++p) send(p, kDecision, m);
    apply(run, d);
  }
  bool all_over = true;
  for (int p = 0; p < size_; ++p)
    all_over = all_over && (share_empty(t, p) || t.over[static_cast<std::size_t>(p)]);
  if (all_over) finish_run(run);
}

void Job::finish_run(std::uint64_t run) {
  Table& t = tables_[run];
  t.done = true;
  for (int p = 1; p < size_; ++p) send(p, kRunDone, Pack().u64(run).take());
  Local& l = local_[run];
  l.held.push_back(
      Decision{~std::uint64_t(0)});  // the end marker: done once every frame before it is handed on
  events_.push_back(JobEvent{JobEvent::Type::RunDone, run});
}

void Job::apply(std::uint64_t run, const Decision& d) {
  local_[run].held.push_back(d);  // handed to the pipeline by the job's thread, in order
}

void Job::on_message(int from, int tag, const Bytes& bytes) {
  BytesReader u(bytes);
  switch (tag) {
    case kRunStart: {
      JobEvent e;
      e.type = JobEvent::Type::RunStart;
      e.run_id = u.get<std::uint64_t>();
      e.ranks = static_cast<std::uint32_t>(u.get<std::uint64_t>());
      e.dir = u.str();
      e.resume = u.get<std::uint64_t>() != 0;
      e.config = u.str();
      e.slot = static_cast<int>(u.get<std::uint64_t>());
      Local& l = local_[e.run_id];
      l.ranks = e.ranks;
      l.slot = e.slot;
      events_.push_back(std::move(e));
      break;
    }
    case kOutcome: {
      const std::uint64_t run = u.get<std::uint64_t>(), frame = u.get<std::uint64_t>();
      Outcome o;
      o.step = static_cast<std::int64_t>(u.get<std::uint64_t>());
      o.part = static_cast<Part>(u.get<std::uint64_t>());
      o.complete = u.get<std::uint64_t>() != 0;
      o.heard = static_cast<int>(u.get<std::uint64_t>());
      leader_outcome(run, from, frame, o);
      break;
    }
    case kOver:
      leader_over(u.get<std::uint64_t>(), from);
      break;
    case kDecision: {
      const std::uint64_t run = u.get<std::uint64_t>();
      Decision d;
      d.frame = u.get<std::uint64_t>();
      d.step = static_cast<std::int64_t>(u.get<std::uint64_t>());
      d.write = u.get<std::uint64_t>() != 0;
      d.complete = u.get<std::uint64_t>() != 0;
      d.heard = static_cast<int>(u.get<std::uint64_t>());
      apply(run, d);
      break;
    }
    case kExpect: {
      const std::uint64_t run = u.get<std::uint64_t>(), frame = u.get<std::uint64_t>();
      events_.push_back(JobEvent{JobEvent::Type::Expect, run, frame});
      break;
    }
    case kRunDone: {
      const std::uint64_t run = u.get<std::uint64_t>();
      local_[run].held.push_back(Decision{~std::uint64_t(0)});
      events_.push_back(JobEvent{JobEvent::Type::RunDone, run});
      break;
    }
    case kStop:
      stopping_ = true;
      events_.push_back(JobEvent{JobEvent::Type::Stop});
      break;
    case kStopRequest:
      stop_requested_ = true;
      break;
    default:
      spdlog::error("server process {}: a control message of unknown kind {} from process {}", rank_, tag,
                    from);
  }
}

void Job::loop() {
  struct Sending {
    MPI_Request request;
    Bytes bytes;
  };
  std::vector<std::unique_ptr<Sending>> sending;
  auto idle = std::chrono::microseconds(200);
  for (;;) {
    bool busy = false;
    std::vector<std::pair<int, std::pair<int, Bytes>>> out;
    std::vector<std::pair<RunSink, CompleteFrame>> hand;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (leader())
        for (auto& [run, t] : tables_) decide(run);  // frames waiting for a process asked for them
      // The decided frames each run's pipeline takes, in order, once it is there.
      for (auto& [run, l] : local_) {
        if (!l.sink) continue;
        std::size_t used = 0;
        for (const Decision& d : l.held) {
          ++used;
          if (d.frame == ~std::uint64_t(0)) {
            l.done = true;
            continue;
          }
          CompleteFrame f;
          if (auto it = l.parked.find(d.frame); it != l.parked.end()) f = std::move(it->second);
          // Parts of this frame and of those decided before it are not asked for any more.
          l.parked.erase(l.parked.begin(), l.parked.upper_bound(d.frame));
          if (!d.write) continue;
          f.frame = d.frame;
          f.step = d.step;
          f.ranks = static_cast<int>(l.ranks);
          f.ranks_heard = d.heard;
          f.complete = d.complete;
          f.comm = slots_.at(static_cast<std::size_t>(l.slot)).get();
          hand.emplace_back(*l.sink, std::move(f));
        }
        l.held.erase(l.held.begin(), l.held.begin() + static_cast<std::ptrdiff_t>(used));
        if (used) handed_.notify_all();
      }
      out.swap(outbox_);
      handing_ = !hand.empty();
    }
    for (auto& [sink, f] : hand) sink.enqueue(std::move(f));  // may wait for the writers: back-pressure
    if (!hand.empty()) {
      std::lock_guard<std::mutex> lock(mutex_);
      handing_ = false;
      handed_.notify_all();
    }
    busy = busy || !hand.empty();
    for (auto& [to, m] : out) {
      auto s = std::make_unique<Sending>();
      s->bytes = std::move(m.second);
      MPI_Isend(s->bytes.data(), static_cast<int>(s->bytes.size()), MPI_BYTE, to, m.first, control_,
                &s->request);
      sending.push_back(std::move(s));
      busy = true;
    }
    for (std::size_t i = 0; i < sending.size();) {
      int done = 0;
      MPI_Test(&sending[i]->request, &done, MPI_STATUS_IGNORE);
      if (done) {
        sending[i] = std::move(sending.back());
        sending.pop_back();
      } else {
        ++i;
      }
    }
    for (;;) {
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, control_, &flag, &st);
      if (!flag) break;
      int n = 0;
      MPI_Get_count(&st, MPI_BYTE, &n);
      Bytes bytes(static_cast<std::size_t>(n));
      MPI_Recv(bytes.data(), n, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, control_, MPI_STATUS_IGNORE);
      busy = true;
      std::lock_guard<std::mutex> lock(mutex_);
      try {
        on_message(st.MPI_SOURCE, st.MPI_TAG, bytes);
      } catch (const std::exception& e) {
        spdlog::error("server process {}: a control message from process {}: {}", rank_, st.MPI_SOURCE,
                      e.what());
      }
    }
    if (quit_.load()) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (outbox_.empty() && sending.empty()) break;
    }
    if (busy) {
      idle = std::chrono::microseconds(200);
    } else {
      std::this_thread::sleep_for(idle);
      idle = std::min(idle * 2, std::chrono::microseconds(5000));
    }
  }
}

}  // namespace povstream::server::cluster
