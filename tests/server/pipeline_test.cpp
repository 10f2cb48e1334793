// The frame pipeline: frames are written on several writer threads at once and committed in order.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <thread>

#include "povstream/scene/atomic_file.hpp"
#include "povstream/server/frame_pipeline.hpp"
#include "povstream/server/manifest.hpp"
#include "povstream/test/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;
using namespace povstream::server;

using povstream::test::TempDir;

namespace {

// A stage whose frame 0 is slow: it waits until frame 1 has been written completely (by another writer
// thread) and then looks whether frame 1 was committed before it, which must not happen.
class SlowFirstFrame : public Stage {
 public:
  explicit SlowFirstFrame(fs::path out) : out_(std::move(out)) {}
  PayloadKind kind() const override { return PayloadKind::DensField; }
  std::string globals_section(const RunConfig&) const override { return "// test section\n"; }
  std::vector<SceneFile> static_files(const RunConfig&) const override { return {{"static.inc", "//\n"}}; }
  void write(const RunConfig&, const CompleteFrame& f, const std::string&, WrittenFrame& w) const override {
    w.scene_files.push_back({"frame" + std::to_string(f.frame) + ".inc", "// frame\n"});
    std::unique_lock<std::mutex> lock(mutex_);
    if (f.frame == 1) {
      frame1_written_ = true;
      cv_.notify_all();
      return;
    }
    if (f.frame != 0) return;
    overlapped_ = cv_.wait_for(lock, seconds(30), [&] { return frame1_written_; });
    lock.unlock();
    // Frame 1 is written; a pipeline that commits out of order would have made it visible by now.
    for (int i = 0; i < 30 && !committed_early_; ++i) {
      committed_early_ = fs::exists(out_ / "frame1.inc") || fs::exists(out_ / "manifest.tsv");
      std::this_thread::sleep_for(milliseconds(10));
    }
  }
  fs::path out_;
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  mutable bool frame1_written_ = false, overlapped_ = false;
  mutable std::atomic<bool> committed_early_{false};
};

}  // namespace

TEST(FramePipeline, WritesFramesInParallelAndCommitsThemInOrder) {
  TempDir dir;
  auto stage = std::make_unique<SlowFirstFrame>(dir.path());
  auto* probe = stage.get();
  std::vector<std::unique_ptr<Stage>> stages;
  stages.push_back(std::move(stage));
  PipelineOptions o;
  o.out = dir.path().string();
  o.writers = 2;
  auto run = make_run_config(7, 1, "run.prm", "povray { }", {4, 4, 4}, 1.0, {});
  {
    FramePipeline p(o, nullptr, std::move(stages));
    for (std::uint64_t f = 0; f < 6; ++f) {
      CompleteFrame frame;
      frame.frame = f;
      frame.step = std::int64_t(10 * f);
      p.enqueue(run, std::move(frame));
    }
    p.close();
    EXPECT_EQ(p.written(), 6u);
    EXPECT_EQ(p.failed(), 0u);
  }
  EXPECT_TRUE(probe->overlapped_) << "frame 1 was not written while frame 0 was";
  EXPECT_FALSE(probe->committed_early_) << "frame 1 was committed before frame 0";
  for (int f = 0; f < 6; ++f) EXPECT_TRUE(fs::exists(dir.path() / ("frame" + std::to_string(f) + ".inc")));
  EXPECT_TRUE(fs::exists(dir.path() / "static.inc"));
  const std::string globals = povstream::scene::read_file((dir.path() / "Globals.inc").string());
  EXPECT_NE(globals.find("// test section"), std::string::npos) << globals;
  const auto manifest = Manifest::read(dir.path().string());
  ASSERT_EQ(manifest.size(), 6u);
  EXPECT_EQ(manifest[5].step, 50);
}
