// The preview lane (--preview DIR): which frames it renders, the files and the page it writes, and that
// its renders are real POV-Ray pictures without photons.
#include "povstream/server/preview.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "povstream/test/files.hpp"
#include "povstream/test/temp_dir.hpp"
#include "render_backend.hpp"

namespace fs = std::filesystem;
using namespace std::chrono;
using namespace povstream::server;

using povstream::test::slurp;
using povstream::test::TempDir;

namespace {

void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// The picture's RGB bytes, decoded by ffmpeg (PNG files differ in their metadata, pictures must not).
std::string pixels(const std::string& png) {
  const fs::path tmp =
      fs::temp_directory_path() / ("povstream-preview-px-" + std::to_string(getpid()) + ".png");
  std::ofstream(tmp, std::ios::binary) << png;
  const std::string cmd = "ffmpeg -loglevel error -i '" + tmp.string() + "' -f rawvideo -pix_fmt rgb24 -";
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[65536];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    pclose(p);
  }
  fs::remove(tmp);
  return out;
}

PreviewFrame frame(std::uint64_t f, std::int64_t step, int cam = 0) {
  return {f, step, cam, system_clock::from_time_t(1797355831)};  // 2026-12-15 17:30:31 UTC
}

// Cam0.pov of a scene whose colour is the frame: red rgb <timestep/10, 0, 0>, no lights needed.
void colour_scene(const fs::path& out) {
  put(out / "Cam0.pov",
      "#version 3.7;\nglobal_settings { assumed_gamma 1.0 }\n"
      "camera { location <0, 0, -5> look_at 0 }\n"
      "background { rgb <timestep / 10, 0, 0> }\n");
}

}  // namespace

TEST(PreviewQueue, NewestOnlyReplacesTheWaitingFramesAndCountsThem) {
  PreviewQueue q(true);
  q.push(frame(1, 10));
  q.push(frame(2, 20));
  q.push(frame(3, 30));
  EXPECT_EQ(q.size(), 1u);
  EXPECT_EQ(q.skipped(), 2u);
  std::uint64_t skipped = 99;
  auto f = q.pop(&skipped);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->frame, 3u);
  EXPECT_EQ(skipped, 2u);
  EXPECT_FALSE(q.pop());
  q.push(frame(4, 40));
  f = q.pop(&skipped);
  EXPECT_EQ(f->frame, 4u);
  EXPECT_EQ(skipped, 0u);  // nothing replaced since the last pop
  EXPECT_EQ(q.skipped(), 2u);
}

TEST(PreviewQueue, EveryFrameInOrderWhenNotNewestOnly) {
  PreviewQueue q(false);
  for (std::uint64_t i = 0; i < 5; ++i) q.push(frame(i, 10 * i));
  for (std::uint64_t i = 0; i < 5; ++i) EXPECT_EQ(q.pop()->frame, i);
  EXPECT_EQ(q.skipped(), 0u);
}

TEST(PreviewPage, ShowsTheLatestFrameItsStepAndTimeAndTheStrip) {
  PreviewState s;
  s.latest = frame(7, 700);
  s.strip = {frame(7, 700), frame(5, 500), frame(2, 200)};
  s.rendered = 3;
  s.skipped = 4;
  s.refresh_s = 3;
  s.last_error = "povray failed: <parse error> & more";
  const std::string page = preview_page(s);
  // The script reloads the page (keeping its fragment); the meta refresh is for browsers without script.
  EXPECT_NE(page.find("<noscript><meta http-equiv=\"refresh\" content=\"3\"></noscript>"), std::string::npos);
  EXPECT_EQ(page.find("<meta http-equiv"), page.find("<noscript>") + 10);  // no other meta refresh
  EXPECT_NE(page.find("setTimeout(function () { location.reload(); }, 3 * 1000);"), std::string::npos);
  EXPECT_NE(page.find("src=\"latest.png?frame=7\""), std::string::npos);
  EXPECT_NE(page.find("<p id=\"info\" data-frame=\"7\" data-step=\"700\">latest: frame 7 · step 700 · "
                      "written 2026-12-15 17:30:31 UTC · camera 0</p>"),
            std::string::npos);
  EXPECT_NE(page.find("<p id=\"caption\">frame 7 · step 700</p>"), std::string::npos);
  EXPECT_NE(page.find("3 rendered, 4 skipped"), std::string::npos);
  EXPECT_NE(page.find("&lt;parse error&gt; &amp; more"), std::string::npos);
  EXPECT_EQ(page.find("<parse error>"), std::string::npos);
  // The strip newest first.
  const auto a = page.find("strip/Cam0_7.png"), b = page.find("strip/Cam0_5.png"),
             c = page.find("strip/Cam0_2.png");
  ASSERT_NE(c, std::string::npos);
  EXPECT_LT(a, b);
  EXPECT_LT(b, c);
  // Relative links only: the page works from a file:// URL wherever DIR is.
  EXPECT_EQ(page.find("http://"), std::string::npos);
  EXPECT_EQ(page.find("src=\"/"), std::string::npos);

  EXPECT_EQ(page.substr(page.size() - 8), "</html>\n");

  PreviewState empty;
  const std::string waiting = preview_page(empty);
  EXPECT_NE(waiting.find("waiting for the first frame"), std::string::npos);
  EXPECT_EQ(waiting.find("latest.png"), std::string::npos);
  EXPECT_EQ(waiting.find("id=\"nav\""), std::string::npos);  // nothing to step through
  EXPECT_NE(waiting.find("location.reload()"), std::string::npos);  // but it reloads
}

// What the script steps through: each strip entry's frame, step and file as data- attributes (a page on a
// file:// URL may not fetch latest.json), a link to the picture for browsers without script, the buttons
// hidden until the script shows them, and the latest frame's the first data-frame of the page (readers
// of the page take that one).
TEST(PreviewPage, TheStripCarriesFrameStepAndFileForStepping) {
  PreviewState s;
  s.latest = frame(12, 1200, 3);
  s.strip = {frame(12, 1200, 3), frame(9, 900, 3)};
  const std::string page = preview_page(s);
  const std::string entry9 =
      "<figure data-frame=\"9\" data-step=\"900\" data-file=\"strip/Cam3_9.png\"><a href=\"strip/Cam3_9.png\">"
      "<img src=\"strip/Cam3_9.png\" alt=\"frame 9 · step 900\"></a><figcaption>frame 9 · step 900</figcaption>"
      "</figure>\n";
  EXPECT_NE(page.find(entry9), std::string::npos);
  EXPECT_LT(page.find("data-file=\"strip/Cam3_12.png\""), page.find(entry9));  // newest first
  EXPECT_EQ(page.find("data-frame=\""), page.find("<p id=\"info\" data-frame=\"12\"") + 13);
  EXPECT_NE(page.find("<p id=\"nav\" hidden><button id=\"older\" type=\"button\">◀ older</button> "
                      "<button id=\"newer\" type=\"button\">newer ▶</button> "
                      "<button id=\"live\" type=\"button\">latest</button>"),
            std::string::npos);
  EXPECT_NE(page.find("<img id=\"picture\" src=\"latest.png?frame=12\""), std::string::npos);
  // The script keeps the choice in the fragment and shows what it reads with textContent only.
  EXPECT_NE(page.find("/^#frame=([0-9]+)$/"), std::string::npos);
  EXPECT_EQ(page.find("innerHTML"), std::string::npos);
  // One script, closed once: nothing in it ends it early.
  EXPECT_EQ(page.find("<script>"), page.rfind("<script>"));
  EXPECT_EQ(page.find("</script>"), page.rfind("</script>"));
  EXPECT_LT(page.find("</script>"), page.find("</body>"));
}

TEST(PreviewPage, JsonHasTheLatestFrameAndTheCounts) {
  PreviewState s;
  s.latest = frame(7, 700);
  s.strip = {frame(7, 700)};
  s.rendered = 1;
  s.last_error = "a \"quoted\"\nline";
  const std::string j = preview_json(s);
  EXPECT_NE(j.find("\"frame\": 7,"), std::string::npos);
  EXPECT_NE(j.find("\"step\": 700,"), std::string::npos);
  EXPECT_NE(j.find("\"written_unix\": 1797355831,"), std::string::npos);
  EXPECT_NE(j.find("\"last_error\": \"a \\\"quoted\\\"\\u000aline\""), std::string::npos);
  EXPECT_NE(j.find("\"strip\": [{\"frame\": 7, \"step\": 700, \"file\": \"strip/Cam0_7.png\"}]"),
            std::string::npos);
}

// Photons off means the picture of the same scene without its global photons block, pixel for pixel.
TEST(RenderPreview, PhotonsOffGivesThePictureWithoutPhotons) {
  TempDir with, without;
  const std::string scene =
      "camera { location <0, 3, -5> look_at 0 }\n"
      "light_source { <5, 10, -5> color rgb 1 photons { refraction on reflection on } }\n"
      "plane { y, -1 pigment { rgb 1 } }\n"
      "sphere { 0, 1 pigment { rgbf <1, 1, 1, 0.9> } interior { ior 1.5 }\n"
      "  photons { target refraction on reflection on } }\n";
  put(with.path() / "Cam0.pov",
      "#version 3.7;\nglobal_settings { assumed_gamma 1.0 photons { count 20000 } }\n" + scene);
  put(without.path() / "Cam0.pov", "#version 3.7;\nglobal_settings { assumed_gamma 1.0 }\n" + scene);
  PreviewSettings s;
  s.width = 64;
  s.height = 48;
  std::string off, on, none;
  ASSERT_EQ(render_preview(with.path().string(), frame(0, 0), s, off), "");
  ASSERT_EQ(render_preview(without.path().string(), frame(0, 0), s, none), "");
  s.photons = true;
  ASSERT_EQ(render_preview(with.path().string(), frame(0, 0), s, on), "");
  const std::string p_off = pixels(off), p_on = pixels(on), p_none = pixels(none);
  ASSERT_EQ(p_none.size(), 64u * 48u * 3u);
  EXPECT_EQ(p_off, p_none) << "photons off still shows photons";
  EXPECT_NE(p_on, p_none) << "the scene's photons do not show even when asked for (the test scene is wrong)";
  // No temporaries are left in the output directory.
  for (const auto& e : fs::directory_iterator(with.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

// The lane declares povstream_photons as --preview-photons says, as the render queue does: the scene's
// own photons (those povstream writes in Globals.inc) switch on it.
TEST(RenderPreview, DeclaresPovstreamPhotons) {
  TempDir out;
  put(out.path() / "Cam0.pov",
      "#version 3.7;\n#ifndef (povstream_photons) #error \"povstream_photons is not declared\" #end\n"
      "#if (povstream_photons) #error \"photons are on\" #end\n"
      "camera { location <0, 0, -3> look_at 0 }\nsphere { 0, 1 pigment { rgb 1 } }\n");
  PreviewSettings s;
  s.width = 16;
  s.height = 12;
  std::string png;
  EXPECT_EQ(render_preview(out.path().string(), frame(0, 0), s, png), "");
  EXPECT_FALSE(png.empty());
  s.photons = true;
  EXPECT_NE(render_preview(out.path().string(), frame(0, 0), s, png).find("photons are on"),
            std::string::npos);
}

// The preview's povray command line is the render queue's for the same frame and settings, its wrapper
// scene and temporary picture aside: povstream_photons is declared as --preview-photons says.
TEST(RenderPreview, CommandLineIsTheRenderQueuesAndDeclaresPovstreamPhotons) {
  for (bool photons : {false, true}) {
    PreviewSettings s;
    s.photons = photons;
    const PreviewFrame f = frame(7, 700, 2);
    const PreviewRun run = preview_run(f, s);
    EXPECT_EQ(run.scene, ".preview-Cam2.pov");
    EXPECT_EQ(run.picture.rfind(".preview-Cam2_7.", 0), 0u) << run.picture;
    const RenderJob job{f.frame, f.camera};
    const auto queue = detail::povray_argv(job, s, detail::temporary_png(job));
    ASSERT_EQ(run.argv.size(), queue.size());
    for (std::size_t i = 0; i < queue.size(); ++i)
      if (queue[i].rfind("+I", 0) == 0)
        EXPECT_EQ(run.argv[i], "+I" + run.scene);
      else if (queue[i].rfind("+O", 0) == 0)
        EXPECT_EQ(run.argv[i], "+O" + run.picture);
      else
        EXPECT_EQ(run.argv[i], queue[i]) << "argument " << i;
    const std::string declared = std::string("Declare=povstream_photons=") + (photons ? "1" : "0");
    EXPECT_NE(std::find(run.argv.begin(), run.argv.end(), declared), run.argv.end()) << declared;
    EXPECT_NE(std::find(run.argv.begin(), run.argv.end(), "Declare=timestep=7"), run.argv.end());
  }
}

TEST(RenderPreview, ErrorsNameTheCauseWithPovRaysLines) {
  TempDir out;
  std::string png;
  EXPECT_NE(render_preview(out.path().string(), frame(0, 0, 3), PreviewSettings{}, png).find("no Cam3.pov"),
            std::string::npos);
  put(out.path() / "Cam0.pov", "#version 3.7;\nsphere { 0, 1 pigment { rgb nonsense_identifier } }\n");
  const std::string e = render_preview(out.path().string(), frame(0, 0), PreviewSettings{}, png);
  EXPECT_NE(e.find("povray failed"), std::string::npos) << e;
  EXPECT_NE(e.find("nonsense_identifier"), std::string::npos) << e;
  EXPECT_TRUE(png.empty());
}

// A preview stopped half way leaves nothing behind: neither its picture nor POV-Ray's .pov-state (which
// POV-Ray writes from the start of a render and removes only when the render ends by itself).
TEST(RenderPreview, CancelledLeavesNoTemporaries) {
  TempDir out;
  put(out.path() / "Cam0.pov",
      "#version 3.7;\ncamera { location <0, 0, -5> look_at 0 }\nlight_source { <5, 5, -5> color rgb 1 }\n"
      "sphere { 0, 1 pigment { rgb 1 } finish { reflection 0.5 } }\nplane { y, -1 pigment { checker } }\n");
  PreviewSettings s;
  s.width = 4000;
  s.height = 3000;
  s.antialias = 0.01;
  std::atomic<bool> cancel{false}, saw_state{false};
  std::thread stopper([&] {
    for (int i = 0; i < 1200 && !saw_state; ++i) {
      for (const auto& e : fs::directory_iterator(out.path()))
        if (e.path().extension() == ".pov-state") saw_state = true;
      std::this_thread::sleep_for(milliseconds(100));
    }
    cancel = true;
  });
  std::string png;
  const std::string e = render_preview(out.path().string(), frame(0, 0), s, png, &cancel);
  stopper.join();
  EXPECT_EQ(e, "cancelled");
  ASSERT_TRUE(saw_state) << "POV-Ray wrote no .pov-state while rendering: this test tests nothing";
  for (const auto& f : fs::directory_iterator(out.path())) {
    const std::string name = f.path().filename().string();
    EXPECT_TRUE(name == "Cam0.pov" || name == ".preview-Cam0.pov") << "left behind: " << name;
  }
}

// Every offered frame in order (render DIR --preview): the strip keeps the newest `strip`, latest.png is
// the last frame's picture, the older strip pictures are removed, and the page names exactly the strip.
TEST(PreviewLane, WritesLatestTheBoundedStripAndThePage) {
  TempDir out, prev;
  colour_scene(out.path());
  fs::create_directories(prev.path() / "strip");
  put(prev.path() / "strip" / "Cam0_99.png", "an earlier run's preview");
  put(prev.path() / "strip" / "notes.txt", "not ours");
  PreviewOptions o;
  o.dir = prev.path().string();
  o.strip = 3;
  o.newest_only = false;
  o.settings.width = 16;
  o.settings.height = 12;
  {
    PreviewLane lane(out.path().string(), o);
    EXPECT_NE(slurp(prev.path() / "index.html").find("waiting for the first frame"), std::string::npos);
    EXPECT_FALSE(fs::exists(prev.path() / "strip" / "Cam0_99.png"));  // the earlier run's strip is gone
    EXPECT_TRUE(fs::exists(prev.path() / "strip" / "notes.txt"));     // and nothing else
    for (std::uint64_t f = 0; f < 6; ++f) lane.offer(frame(f, 100 * f));
    lane.close();
    EXPECT_EQ(lane.rendered(), 6u);
    EXPECT_EQ(lane.skipped(), 0u);
    EXPECT_EQ(lane.failed(), 0u);
  }
  std::vector<std::string> strip;
  for (const auto& e : fs::directory_iterator(prev.path() / "strip"))
    if (e.path().extension() == ".png") strip.push_back(e.path().filename().string());
  std::sort(strip.begin(), strip.end());
  EXPECT_EQ(strip, (std::vector<std::string>{"Cam0_3.png", "Cam0_4.png", "Cam0_5.png"}));
  const std::string latest = slurp(prev.path() / "latest.png");
  EXPECT_EQ(latest, slurp(prev.path() / "strip" / "Cam0_5.png"));
  // Frame 5's colour: red 0.5 (gamma 1.0 written as sRGB by POV-Ray: well above half of 255).
  const std::string px = pixels(latest);
  ASSERT_EQ(px.size(), 16u * 12u * 3u);
  EXPECT_GT(static_cast<unsigned char>(px[0]), 150);
  EXPECT_LT(static_cast<unsigned char>(px[1]), 10);
  EXPECT_NE(pixels(slurp(prev.path() / "strip" / "Cam0_3.png")), px);
  const std::string page = slurp(prev.path() / "index.html");
  EXPECT_NE(page.find("frame 5 · step 500"), std::string::npos);
  for (const char* f : {"Cam0_3", "Cam0_4", "Cam0_5"}) EXPECT_NE(page.find(f), std::string::npos) << f;
  EXPECT_EQ(page.find("Cam0_2"), std::string::npos);
  EXPECT_NE(slurp(prev.path() / "latest.json").find("\"frame\": 5,"), std::string::npos);
}

TEST(PreviewLane, AFailedPreviewIsCountedAndShown) {
  TempDir out, prev;
  colour_scene(out.path());
  PreviewOptions o;
  o.dir = prev.path().string();
  o.newest_only = false;
  o.settings.width = 8;
  o.settings.height = 8;
  PreviewLane lane(out.path().string(), o);
  lane.offer(frame(0, 0, 4));  // no Cam4.pov
  lane.close();
  EXPECT_EQ(lane.failed(), 1u);
  EXPECT_NE(slurp(prev.path() / "index.html").find("last preview failed: frame 0: no Cam4.pov"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(prev.path() / "latest.png"));
}

TEST(PreviewLane, RefusesTheOutputDirectoryAndItsPng) {
  TempDir out;
  colour_scene(out.path());
  PreviewOptions o;
  o.dir = out.path().string();
  EXPECT_THROW(PreviewLane(out.path().string(), o), std::invalid_argument);
  o.dir = (out.path() / "png" / ".").string();
  EXPECT_THROW(PreviewLane(out.path().string(), o), std::invalid_argument);
  o.dir = out.path().string() + "/png/";
  EXPECT_THROW(PreviewLane(out.path().string(), o), std::invalid_argument);
  o.dir = (out.path() / "preview").string();
  EXPECT_NO_THROW(PreviewLane(out.path().string(), o));
}

TEST(PreviewLane, CancelStopsWithoutRenderingWhatWaits) {
  TempDir out, prev;
  colour_scene(out.path());
  PreviewOptions o;
  o.dir = prev.path().string();
  o.newest_only = false;
  o.settings.width = 8;
  o.settings.height = 8;
  PreviewLane lane(out.path().string(), o);
  for (std::uint64_t f = 0; f < 50; ++f) lane.offer(frame(f, f));
  lane.cancel();
  EXPECT_LT(lane.rendered(), 50u);
  // The page has the counts as the lane ended.
  EXPECT_NE(slurp(prev.path() / "latest.json").find("\"rendered\": " + std::to_string(lane.rendered()) + ","),
            std::string::npos);
  lane.offer(frame(60, 60));  // after cancel: dropped
  lane.close();
  EXPECT_FALSE(fs::exists(prev.path() / "strip" / "Cam0_60.png"));
}

// The output full or unwritable when the preview's wrapper scene is written: the preview fails with the
// cause (the lane counts it and goes on); it used to throw out of the lane's thread and end the server.
TEST(RenderPreview, AWrapperThatCannotBeWrittenFailsThePreview) {
  TempDir out;
  colour_scene(out.path());
  fs::create_directories(out.path() / ".preview-Cam0.pov");  // rename(2) over a directory fails
  std::string png;
  std::string e;
  ASSERT_NO_THROW(e = render_preview(out.path().string(), frame(0, 0), PreviewSettings{}, png));
  EXPECT_NE(e.find(".preview-Cam0.pov"), std::string::npos) << e;
  EXPECT_TRUE(png.empty());
}

// A picture is published only whole: its PNG signature first and its IEND chunk last.
TEST(PngProblem, AWholePictureOnlyNotATruncatedOne) {
  TempDir out;
  colour_scene(out.path());
  std::string png;
  ASSERT_EQ(render_preview(out.path().string(), frame(0, 0), PreviewSettings{}, png), "");
  const fs::path whole = out.path() / "whole.png", cut = out.path() / "cut.png",
                 text = out.path() / "text.png";
  std::ofstream(whole, std::ios::binary) << png;
  std::ofstream(cut, std::ios::binary) << png.substr(0, png.size() - 1);
  std::ofstream(text, std::ios::binary) << std::string(100, 'x');
  EXPECT_EQ(detail::png_problem(whole.string()), "");
  EXPECT_NE(detail::png_problem(cut.string()).find("truncated"), std::string::npos);
  EXPECT_NE(detail::png_problem(text.string()).find("not a PNG"), std::string::npos);
  EXPECT_NE(detail::png_problem((out.path() / "none.png").string()).find("cannot open"), std::string::npos);
}
