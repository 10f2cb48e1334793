// Frames that cannot be written (disk full, output unwritable) are lost, not retried: what the server
// logs through an outage, and a real pipeline that loses frames, goes on and writes again by itself.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "povstream/scene/atomic_file.hpp"
#include "povstream/server/frame_pipeline.hpp"
#include "povstream/server/frame_writer.hpp"
#include "povstream/test/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;
using namespace povstream::server;

using povstream::test::TempDir;

namespace {

// The default logger's lines while it lives.
struct CapturedLog {
  std::ostringstream text;
  std::shared_ptr<spdlog::logger> previous = spdlog::default_logger();
  CapturedLog() {
    auto logger =
        std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::ostream_sink_mt>(text));
    logger->set_pattern("[%l] %v");
    spdlog::set_default_logger(logger);
  }
  ~CapturedLog() { spdlog::set_default_logger(previous); }
  std::vector<std::string> lines() const {
    std::vector<std::string> out;
    std::istringstream in(text.str());
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
  }
};

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// Each frame writes top<f>.dat at the top of the output, then dat/<f>.dat; its scene file frame<f>.inc.
class TwoFiles : public Stage {
 public:
  PayloadKind kind() const override { return PayloadKind::DensField; }
  std::string globals_section(const RunConfig&) const override { return "// test section\n"; }
  std::vector<SceneFile> static_files(const RunConfig&) const override { return {{"static.inc", "//\n"}}; }
  void write(const RunConfig&, const CompleteFrame& f, const std::string& out,
             WrittenFrame& w) const override {
    for (const std::string rel :
         {"top" + std::to_string(f.frame) + ".dat", "dat/" + std::to_string(f.frame) + ".dat"}) {
      povstream::scene::write_file_atomic(out + "/" + rel, "data\n", 5);
      w.files.push_back(rel);
    }
    w.scene_files.push_back({"frame" + std::to_string(f.frame) + ".inc", "// frame\n"});
  }
};

template <class F>
void wait_until(F done) {  // a hang guard only
  for (int i = 0; i < 6000 && !done(); ++i) std::this_thread::sleep_for(milliseconds(10));
  ASSERT_TRUE(done());
}

}  // namespace

TEST(WriteOutage, TheFirstLossesInDetailThenSummariesThenResumed) {
  CapturedLog log;
  WriteOutage o("/out");
  for (std::uint64_t f = 100; f < 1100; ++f)
    o.lost(f, "cannot write /out/dat/x_" + std::to_string(f) + ".df3: No space left on device");
  EXPECT_TRUE(o.ongoing());
  o.written(1100);
  EXPECT_FALSE(o.ongoing());
  o.written(1101);  // no second line
  const auto l = log.lines();
  ASSERT_EQ(l.size(), 7u) << log.text.str();
  EXPECT_TRUE(contains(l[0],
                       "[error] output /out is not writable: frame 100 lost: cannot write "
                       "/out/dat/x_100.df3: No space left on device. The stream goes on"))
      << l[0];
  EXPECT_TRUE(contains(l[1], "[error] frame 101 lost: cannot write /out/dat/x_101.df3")) << l[1];
  EXPECT_TRUE(contains(l[2], "frame 102 lost") &&
              contains(l[2], "(further losses of this outage are summarised)"));
  EXPECT_TRUE(contains(l[3], "still not writable: 10 frames lost since frame 100")) << l[3];
  EXPECT_TRUE(contains(l[4], "still not writable: 100 frames lost since frame 100")) << l[4];
  EXPECT_TRUE(contains(l[5], "still not writable: 1000 frames lost since frame 100")) << l[5];
  EXPECT_TRUE(contains(l[5], "last: frame 1099: cannot write /out/dat/x_1099.df3")) << l[5];
  EXPECT_TRUE(
      contains(l[6], "[warning] writing resumed at frame 1100 after 1000 frames lost (frames 100..1099"))
      << l[6];
  EXPECT_TRUE(contains(l[6], "first error: cannot write /out/dat/x_100.df3: No space left on device"))
      << l[6];
  EXPECT_EQ(o.lost_total(), 1000u);
  EXPECT_EQ(o.outages(), 1u);
}

TEST(WriteOutage, ASecondOutageStartsAfreshAndTheEndIsSummarised) {
  CapturedLog log;
  WriteOutage o("/out");
  o.lost(1, "e1");
  o.written(2);
  o.lost(3, "e3");
  o.lost(4, "e4");
  o.finish();
  o.finish();
  const auto l = log.lines();
  ASSERT_EQ(l.size(), 5u) << log.text.str();
  EXPECT_TRUE(contains(l[2], "not writable: frame 3 lost: e3")) << l[2];
  EXPECT_TRUE(contains(l[4], "was still not writable at the end: 2 frames lost (frames 3..4")) << l[4];
  EXPECT_TRUE(contains(l[4], "last error: e4")) << l[4];
  EXPECT_EQ(o.lost_total(), 3u);
  EXPECT_EQ(o.outages(), 2u);
}

// The output's dat/ is moved aside and replaced by a regular file for frames 2..4 (nothing can be created
// under it), then given back: those frames are lost and leave no file (top<f>.dat, written before the
// failure, is removed again), the pipeline goes on, frames 5 and 6 are written whole and listed, and the log
// says so.
TEST(FramePipeline, FramesThatCannotBeWrittenAreLostAndWritingResumes) {
  CapturedLog log;
  TempDir dir;
  std::vector<std::unique_ptr<Stage>> stages;
  stages.push_back(std::make_unique<TwoFiles>());
  PipelineOptions o;
  o.out = dir.path().string();
  o.writers = 2;
  auto run = make_run_config(7, 1, "run.prm", "povray { }", {4, 4, 4}, 1.0, {});
  FramePipeline p(o, nullptr, std::move(stages));
  const auto put = [&](std::uint64_t f) {
    CompleteFrame frame;
    frame.frame = f;
    frame.step = std::int64_t(10 * f);
    p.enqueue(run, std::move(frame));
  };
  put(0);
  put(1);
  wait_until([&] { return p.written() == 2; });
  fs::rename(dir.path() / "dat", dir.path() / "dat-aside");
  std::ofstream(dir.path() / "dat") << "not a directory\n";
  for (std::uint64_t f = 2; f < 5; ++f) put(f);
  wait_until([&] { return p.failed() == 3; });
  fs::remove(dir.path() / "dat");
  fs::rename(dir.path() / "dat-aside", dir.path() / "dat");
  put(5);
  put(6);
  p.close();
  EXPECT_EQ(p.written(), 4u);
  EXPECT_EQ(p.failed(), 3u);
  for (std::uint64_t f = 0; f < 7; ++f) {
    const bool lost = f >= 2 && f < 5;
    const std::string n = std::to_string(f);
    EXPECT_EQ(fs::exists(dir.path() / ("top" + n + ".dat")), !lost) << f;
    EXPECT_EQ(fs::exists(dir.path() / "dat" / (n + ".dat")), !lost) << f;
    EXPECT_EQ(fs::exists(dir.path() / ("frame" + n + ".inc")), !lost) << f;
  }
  const std::string manifest = povstream::scene::read_file((dir.path() / "manifest.tsv").string());
  EXPECT_TRUE(contains(manifest, "\n0\t") && contains(manifest, "\n1\t") && contains(manifest, "\n5\t") &&
              contains(manifest, "\n6\t") && !contains(manifest, "\n2\t") && !contains(manifest, "\n4\t"))
      << manifest;
  const std::string text = log.text.str();
  EXPECT_TRUE(
      contains(text, "[error] output " + dir.path().string() + " is not writable: frame 2 lost: cannot "))
      << text;
  EXPECT_TRUE(contains(text, "frame 4 lost")) << text;
  EXPECT_TRUE(contains(text, "writing resumed at frame 5 after 3 frames lost (frames 2..4")) << text;
  EXPECT_FALSE(contains(text, "still not writable at the end")) << text;
  for (const auto& e : fs::recursive_directory_iterator(dir.path()))
    EXPECT_FALSE(contains(e.path().filename().string(), ".tmp")) << "temporary left: " << e.path();
}
