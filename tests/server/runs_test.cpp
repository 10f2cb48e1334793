// A standing server: runs one after another and at once, each in its own directory; a rank of a run the
// server does not know is asked to say hello again (Ack.resend); a restarted server resumes a run's
// directory without writing a frame again. Real server, real sockets, hand-made ranks (wire_client.hpp).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "povstream.pb.h"
#include "povstream/scene/df3.hpp"
#include "povstream/server/manifest.hpp"
#include "povstream/server/server.hpp"
#include "povstream/test/eventually.hpp"
#include "povstream/test/files.hpp"
#include "povstream/test/temp_dir.hpp"
#include "spdlog/sinks/ostream_sink.h"
#include "spdlog/spdlog.h"
#include "wire_client.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;
using povstream::server::Manifest;
using povstream::server::test::box;
using povstream::server::test::WireClient;
namespace wire = povstream::wire;

using povstream::test::eventually;
using povstream::test::slurp;
using povstream::test::TempDir;

namespace {

constexpr std::uint64_t kDigest = 0x5eedf00d;

class RunningServer {
 public:
  explicit RunningServer(povstream::server::ServeOptions o) {
    o.listen = "tcp://127.0.0.1:*";
    server_ = std::make_unique<povstream::server::Server>(o);
    endpoint_ = server_->bound_endpoint();
    thread_ = std::thread([this] {
      rc_ = server_->run(stop_);
      done_ = true;
    });
  }
  ~RunningServer() { stop(); }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  bool join_within(milliseconds limit) {
    const auto end = steady_clock::now() + limit;
    while (!done_ && steady_clock::now() < end) std::this_thread::sleep_for(milliseconds(20));
    const bool by_itself = done_;
    stop();
    return by_itself;
  }
  const std::string& endpoint() const { return endpoint_; }
  povstream::server::ServeCounters counters() const { return server_->counters(); }

 private:
  std::unique_ptr<povstream::server::Server> server_;
  std::string endpoint_;
  std::atomic<bool> stop_{false}, done_{false};
  std::thread thread_;
  std::atomic<int> rc_{-1};
};

povstream::server::ServeOptions options(const fs::path& out, bool exit_after_run) {
  povstream::server::ServeOptions o;
  o.out = out.string();
  o.exit_after_run = exit_after_run;
  return o;
}

class CapturedLog {
 public:
  CapturedLog() : previous_(spdlog::default_logger()) {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(text_);
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("captured", sink));
  }
  ~CapturedLog() { spdlog::set_default_logger(previous_); }
  std::string text() {
    spdlog::default_logger()->flush();
    return text_.str();
  }

 private:
  std::shared_ptr<spdlog::logger> previous_;
  std::ostringstream text_;
};

std::string prm(const std::string& filename) {
  return "povray {\n  spacing 1;\n" + (filename.empty() ? "" : "  filename " + filename + ";\n") +
         "  DensField { x L 0..'domainX'; y L 0..'domainY'; z L 1..2; field FIELD_DENS; range 0..1000; "
         "precision 2; }\n"
         "  camera { position L <3,2,20>; lookAt L <3,2,2>; pointlight { position L <3,2,20>; } }\n}\n";
}

// One rank of a 4x4x2 domain; frame f of run `base` carries the value base + f in every cell.
struct Rank {
  WireClient c;
  Rank(const std::string& ep, std::uint64_t run, const std::string& filename = "") : c(ep, 0, run) {
    c.hello(1, kDigest);
    c.config(prm(filename), {4, 4, 2}, kDigest);
  }
  void frame(std::uint64_t f, double value) {
    c.densfield(f, 0, 0, box({1, 1, 1}, {4, 4, 2}), std::vector<double>(32, value));
    c.end_of_frame(f, static_cast<std::int64_t>(f) * 10, 1, kDigest);
  }
  void bye(std::uint64_t n) { c.bye(n, n, 0); }
};

// The quantized value of every cell of a frame's df3 (all cells alike), or -1 if they differ.
long df3_value(const fs::path& dir, std::uint64_t f) {
  const auto d =
      povstream::scene::read_df3((dir / ("dat/DensField0_" + std::to_string(f) + ".df3")).string());
  const long v = d.at(0, 0, 0);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i)
        if (long(d.at(i, j, k)) != v) return -1;
  return v;
}

ino_t inode(const fs::path& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 ? st.st_ino : 0;
}

std::string run_dir(std::uint64_t id) {
  char s[32];
  std::snprintf(s, sizeof s, "run-%016llx", static_cast<unsigned long long>(id));
  return s;
}

// Every file a manifest names exists with the checksum it gives.
void expect_checksums_match(const fs::path& dir) {
  for (const auto& e : Manifest::read(dir.string())) {
    ASSERT_EQ(e.paths.size(), e.checksums.size());
    ASSERT_FALSE(e.paths.empty());
    for (std::size_t i = 0; i < e.paths.size(); ++i)
      EXPECT_EQ(povstream::server::file_crc32((dir / e.paths[i]).string()), e.checksums[i])
          << dir / e.paths[i];
  }
}

}  // namespace

TEST(Runs, ConsecutiveRunsEachGetTheirOwnDirectory) {
  TempDir t;
  const fs::path out = t.path() / "out";
  RunningServer server(options(out, false));
  for (std::uint64_t run : {0xa1ull, 0xb2ull, 0xc3ull}) {
    Rank r(server.endpoint(), run);
    for (std::uint64_t f = 0; f < 3; ++f) r.frame(f, double(run) + f);
    r.bye(3);
    ASSERT_TRUE(
        eventually([&] { return server.counters().frames_written == 3 * (run - 0xa1 + 0x11) / 0x11; }));
  }
  ASSERT_TRUE(eventually([&] { return server.counters().runs_live == 0; }));
  server.stop();
  // The first run writes where a server always wrote; the next ones beside it, by run id.
  const std::vector<std::pair<std::uint64_t, fs::path>> dirs = {
      {0xa1, out}, {0xb2, out / run_dir(0xb2)}, {0xc3, out / run_dir(0xc3)}};
  const povstream::scene::Quantizer q(0, 1000, 2);
  for (const auto& [run, dir] : dirs) {
    const auto m = Manifest::read_file(dir.string());
    ASSERT_TRUE(m.run) << dir;
    EXPECT_EQ(*m.run, run);
    ASSERT_EQ(m.entries.size(), 3u) << dir;
    for (std::uint64_t f = 0; f < 3; ++f) {
      const double v = double(run) + f;
      std::uint8_t code[2];
      q.run(&v, povstream::scene::ValueType::Float64, 1, code);
      EXPECT_EQ(df3_value(dir, f), long(code[0] << 8 | code[1])) << dir << " frame " << f;
      EXPECT_EQ(m.entries[f].ranks, 1);
      EXPECT_EQ(m.entries[f].ranks_heard, 1);
      EXPECT_TRUE(m.entries[f].complete);
    }
    expect_checksums_match(dir);
    EXPECT_TRUE(fs::exists(dir / "Globals.inc"));
  }
  EXPECT_EQ(server.counters().runs, 3u);
}

TEST(Runs, ConcurrentRunsNeverMix) {
  TempDir t;
  const fs::path out = t.path() / "out";
  RunningServer server(options(out, false));
  {
    Rank a(server.endpoint(), 0x111), b(server.endpoint(), 0x222),
        c(server.endpoint(), 0x333, "\"/named/../x\"");
    Rank d(server.endpoint(), 0x444, "\"cases/canal\"");
    for (std::uint64_t f = 0; f < 4; ++f) {
      a.frame(f, 100 + f);
      b.frame(f, 200 + f);
      c.frame(f, 300 + f);
      d.frame(f, 400 + f);
    }
    a.bye(4), b.bye(4), c.bye(4), d.bye(4);
    ASSERT_TRUE(eventually([&] { return server.counters().frames_written == 16; }));
    ASSERT_TRUE(eventually([&] { return server.counters().runs_live == 0; }));
  }
  server.stop();
  // Which of the runs without a usable filename got the root depends on which came first; each of the
  // others is in run-<id>. "/named/../x" is refused (a '..'), "cases/canal" is used.
  std::map<std::uint64_t, fs::path> where;
  for (const auto& e : fs::recursive_directory_iterator(out))
    if (e.path().filename() == "manifest.tsv") {
      const auto m = Manifest::read_file(e.path().parent_path().string());
      ASSERT_TRUE(m.run);
      EXPECT_EQ(where.count(*m.run), 0u);
      where[*m.run] = e.path().parent_path();
    }
  ASSERT_EQ(where.size(), 4u);
  EXPECT_EQ(where[0x444], out / "cases/canal");
  int in_root = 0;
  for (std::uint64_t run : {0x111ull, 0x222ull, 0x333ull}) {
    if (where[run] == out)
      ++in_root;
    else
      EXPECT_EQ(where[run], out / run_dir(run));
  }
  EXPECT_EQ(in_root, 1);
  const povstream::scene::Quantizer q(0, 1000, 2);
  for (const auto& [run, dir] : where) {
    const int base = int(run >> 8) * 100;
    EXPECT_EQ(Manifest::read(dir.string()).size(), 4u);
    for (std::uint64_t f = 0; f < 4; ++f) {
      const double v = base + f;
      std::uint8_t code[2];
      q.run(&v, povstream::scene::ValueType::Float64, 1, code);
      EXPECT_EQ(df3_value(dir, f), long(code[0] << 8 | code[1])) << dir << " frame " << f;
    }
    expect_checksums_match(dir);
  }
}

TEST(Runs, ARankOfAnUnknownRunIsAskedToSayHelloAgain) {
  TempDir t;
  RunningServer server(options(t.path() / "out", false));
  WireClient lost(server.endpoint(), 3, 0x77);
  const auto start = steady_clock::now();
  for (int i = 0; i < 5; ++i) lost.end_of_frame(9, 90, 0, kDigest);
  auto ack = lost.receive(seconds(60));
  ASSERT_TRUE(ack);
  ASSERT_TRUE(ack->has_ack());
  EXPECT_TRUE(ack->ack().resend());
  EXPECT_NE(ack->ack().instance(), 0u);
  EXPECT_EQ(ack->run_id(), 0x77u);
  EXPECT_EQ(ack->rank(), 3u);
  EXPECT_EQ(ack->ack().frames_received(), 0u);
  ASSERT_TRUE(eventually([&] { return server.counters().rejected >= 5; }));
  // At most one request per second on a connection, however many messages come.
  int more = 0;
  while (lost.receive(milliseconds(200))) ++more;
  const double seconds_passed = duration<double>(steady_clock::now() - start).count();
  EXPECT_LE(more, int(seconds_passed) + 1);
  EXPECT_EQ(server.counters().rejected, 5u);
  EXPECT_GE(server.counters().resend_requests, 1u);
  EXPECT_EQ(server.counters().runs, 0u);
}

TEST(Runs, LateMessagesOfAFinishedRunAreRejectedWithAReason) {
  TempDir t;
  CapturedLog log;
  {
    RunningServer server(options(t.path() / "out", false));
    Rank r(server.endpoint(), 0x55);
    r.frame(0, 1);
    r.bye(1);
    ASSERT_TRUE(r.c.receive(seconds(60)));  // the Hello's Ack
    ASSERT_TRUE(eventually(
        [&] { return server.counters().runs_live == 0 && server.counters().frames_written == 1; }));
    r.frame(1, 2);
    ASSERT_TRUE(eventually([&] { return server.counters().rejected >= 2; }));
    server.stop();
    EXPECT_EQ(server.counters().resend_requests, 0u);
    EXPECT_EQ(server.counters().frames_written, 1u);
  }
  EXPECT_NE(log.text().find("message from rank 0 of run 0000000000000055, which has finished"),
            std::string::npos)
      << log.text();
}

TEST(Runs, BeyondTheMostRunsAtOnceAHelloIsRefused) {
  TempDir t;
  CapturedLog log;
  auto o = options(t.path() / "out", false);
  o.max_runs = 2;
  {
    RunningServer server(o);
    Rank a(server.endpoint(), 1), b(server.endpoint(), 2);
    ASSERT_TRUE(eventually([&] { return server.counters().runs == 2; }));
    WireClient c(server.endpoint(), 0, 3);
    c.hello(1, kDigest);
    ASSERT_TRUE(eventually([&] { return server.counters().rejected >= 1; }));
    server.stop();
    EXPECT_EQ(server.counters().runs, 2u);
  }
  EXPECT_NE(log.text().find("hello from rank 0 of run 0000000000000003: 2 runs are being served already"),
            std::string::npos)
      << log.text();
}

// A server stopped (here: as by a signal; the e2e test kills one with SIGKILL) and started again on the
// same --out: the run's ranks say hello again, and the run resumes in its directory: every frame already
// there stays as it is (same file, same bytes), the frames after it are appended.
TEST(Runs, ARestartedServerResumesTheRunWithoutWritingAFrameAgain) {
  TempDir t;
  const fs::path out = t.path() / "out";
  const std::uint64_t run = 0xfeed;
  {
    RunningServer first(options(out, false));
    Rank r(first.endpoint(), run);
    for (std::uint64_t f = 0; f < 3; ++f) r.frame(f, 10 + f);
    ASSERT_TRUE(eventually([&] { return first.counters().frames_written == 3; }));
    first.stop();  // no Bye: the run is not over
  }
  const std::string manifest_before = slurp(out / "manifest.tsv");
  const std::string df3_1 = slurp(out / "dat/DensField0_1.df3");
  const ino_t df3_1_inode = inode(out / "dat/DensField0_1.df3"), globals_inode = inode(out / "Globals.inc");
  ASSERT_NE(df3_1_inode, 0u);
  CapturedLog log;
  {
    RunningServer second(options(out, true));
    Rank r(second.endpoint(), run);
    for (std::uint64_t f = 1; f < 6; ++f) r.frame(f, 500 + f);  // frames 1 and 2 again, other values
    r.bye(6);
    ASSERT_TRUE(second.join_within(minutes(2)));
    EXPECT_EQ(second.counters().frames_written, 3u);
    EXPECT_EQ(second.counters().frames_repeated, 2u);
    EXPECT_EQ(second.counters().runs_resumed, 1u);
  }
  const std::string text = log.text();
  EXPECT_NE(text.find("run 000000000000feed resumed in " + out.string() +
                      ": 3 frames already there (last frame 2)"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("frame 1 (step 10) is already in " + out.string() + "/manifest.tsv: not written again"),
            std::string::npos)
      << text;
  const std::string manifest_after = slurp(out / "manifest.tsv");
  ASSERT_EQ(manifest_after.substr(0, manifest_before.size()), manifest_before);
  const auto m = Manifest::read(out.string());
  ASSERT_EQ(m.size(), 6u);
  EXPECT_EQ(m[5].frame, 5u);
  EXPECT_EQ(slurp(out / "dat/DensField0_1.df3"), df3_1);
  EXPECT_EQ(inode(out / "dat/DensField0_1.df3"), df3_1_inode) << "frame 1 was written again";
  EXPECT_EQ(inode(out / "Globals.inc"), globals_inode) << "the unchanged static scene was written again";
  expect_checksums_match(out);
  EXPECT_FALSE(fs::exists(out / run_dir(run)));
}

// A run whose ranks all went silent is closed after run_idle_s (its frames written), not remembered as
// finished: when a rank sends again it is asked to say hello again, and the run resumes.
TEST(Runs, ASilentRunIsClosedAndResumesWhenItComesBack) {
  TempDir t;
  const fs::path out = t.path() / "out";
  auto o = options(out, false);
  o.run_idle_s = 0.5;
  RunningServer server(o);
  Rank r(server.endpoint(), 0x99);
  r.frame(0, 1);
  ASSERT_TRUE(
      eventually([&] { return server.counters().frames_written == 1 && server.counters().runs_live == 0; }));
  r.frame(1, 2);  // the server no longer knows the run
  std::optional<wire::Header> ack;
  ASSERT_TRUE(eventually([&] {
    ack = r.c.receive(milliseconds(100));
    return ack && ack->has_ack() && ack->ack().resend();
  }));
  Rank again(server.endpoint(), 0x99);
  again.frame(1, 2);
  again.bye(2);
  ASSERT_TRUE(
      eventually([&] { return server.counters().frames_written == 2 && server.counters().runs_live == 0; }));
  server.stop();
  EXPECT_EQ(server.counters().runs_resumed, 1u);
  EXPECT_EQ(Manifest::read(out.string()).size(), 2u);
}
