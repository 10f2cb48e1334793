#include "povstream/server/preview.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <ctime>
#include <filesystem>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "povstream/scene/atomic_file.hpp"
#include "povstream/scene/scene_writer.hpp"
#include "render_backend.hpp"

namespace povstream::server {
namespace fs = std::filesystem;

void PreviewQueue::push(const PreviewFrame& f) {
  if (newest_only_ && !waiting_.empty()) {
    skipped_ += waiting_.size();
    skipped_since_pop_ += waiting_.size();
    waiting_.clear();
  }
  waiting_.push_back(f);
}

std::optional<PreviewFrame> PreviewQueue::pop(std::uint64_t* skipped_before) {
  if (waiting_.empty()) return std::nullopt;
  PreviewFrame f = waiting_.front();
  waiting_.pop_front();
  if (skipped_before) *skipped_before = skipped_since_pop_;
  skipped_since_pop_ = 0;
  return f;
}

namespace {

std::string utc_text(std::chrono::system_clock::time_point t) {
  const std::time_t s = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return buf;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string json_escape(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

std::string settings_text(const PreviewSettings& s) {
  std::ostringstream t;
  t << s.width << "x" << s.height << ", +Q" << s.quality << ", antialias "
    << (s.antialias > 0 ? std::to_string(s.antialias) : std::string("off")) << ", photons "
    << (s.photons ? "as the scene says" : "off");
  return t.str();
}

std::string frame_caption(const PreviewFrame& f) {
  return "frame " + std::to_string(f.frame) + " · step " + std::to_string(f.step);
}

// The page's script: steps through the strip (buttons, the ← and → keys, a click on a thumbnail) and
// reloads the page every refresh_s seconds. The frame chosen lives in the URL's fragment (#frame=N), so a
// reload keeps it and a link shares it. Everything it shows comes from the strip's data- attributes: a
// page opened from a file:// URL may not fetch latest.json. Text goes in with textContent only.
constexpr const char* kPageScript = R"js(
(function () {
  "use strict";
  setTimeout(function () { location.reload(); }, REFRESH_S * 1000);
  var picture = document.getElementById("picture");
  if (!picture) return;
  var info = document.getElementById("info");
  var caption = document.getElementById("caption");
  var note = document.getElementById("note");
  var older = document.getElementById("older");
  var newer = document.getElementById("newer");
  var live = document.getElementById("live");
  var liveSrc = picture.getAttribute("src");
  var figs = Array.prototype.slice.call(document.querySelectorAll("#strip figure"));
  var shown = 0;
  function label(e) { return "frame " + e.dataset.frame + " \u00b7 step " + e.dataset.step; }
  function wanted() {
    var m = /^#frame=([0-9]+)$/.exec(location.hash);
    return m && figs.length ? m[1] : null;
  }
  function show() {
    var want = wanted(), i = 0, gone = false;
    if (want !== null) {
      i = figs.findIndex(function (f) { return f.dataset.frame === want; });
      if (i < 0) { i = figs.length - 1; gone = true; }
    }
    shown = i;
    var pinned = want !== null;
    picture.setAttribute("src", pinned ? figs[i].dataset.file : liveSrc);
    caption.textContent = pinned ? label(figs[i]) : label(info);
    picture.setAttribute("alt", caption.textContent);
    var text = "";
    if (gone)
      text = "frame " + want + " has left the strip: showing the oldest kept, " + label(figs[i]);
    else if (pinned && i > 0)
      text = "an older frame, " + i + " back: the latest is " + label(info);
    note.textContent = text;
    note.hidden = text === "";
    figs.forEach(function (f, j) {
      f.classList.toggle("chosen", j === i);
      if (j === i) f.setAttribute("aria-current", "true"); else f.removeAttribute("aria-current");
    });
    older.disabled = i >= figs.length - 1;
    newer.disabled = !pinned;
    live.disabled = !pinned;
  }
  function choose(j) {  // 0 and below: the latest, live
    j = Math.min(j, figs.length - 1);
    location.replace(j <= 0 ? "#" : "#frame=" + figs[j].dataset.frame);
    show();
  }
  older.addEventListener("click", function () { choose(shown + 1); });
  newer.addEventListener("click", function () { choose(shown - 1); });
  live.addEventListener("click", function () { choose(0); });
  figs.forEach(function (f, j) {
    f.querySelector("a").addEventListener("click", function (e) { e.preventDefault(); choose(j); });
  });
  document.addEventListener("keydown", function (e) {
    if (e.altKey || e.ctrlKey || e.metaKey || e.shiftKey) return;
    if (e.key === "ArrowLeft") choose(shown + 1);
    else if (e.key === "ArrowRight") choose(shown - 1);
    else return;
    e.preventDefault();
  });
  window.addEventListener("hashchange", show);
  document.getElementById("nav").hidden = false;
  show();
})();
)js";

}  // namespace

std::string strip_file(const PreviewFrame& f) {
  return "strip/Cam" + std::to_string(f.camera) + "_" + std::to_string(f.frame) + ".png";
}

std::string preview_page(const PreviewState& s) {
  const std::string refresh = std::to_string(s.refresh_s);
  std::string t;
  t += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  // A static page that reloads itself: no server, opens from a file:// URL. Every file it names is
  // complete before the page that names it is renamed into place. The script reloads it (keeping the
  // fragment, the frame chosen); without script the meta refresh does.
  t += "<noscript><meta http-equiv=\"refresh\" content=\"" + refresh + "\"></noscript>\n";
  t += "<title>povstream preview" + (s.latest ? ": " + frame_caption(*s.latest) : std::string()) +
       "</title>\n";
  // The picture 640 px wide: a 160x120 preview's legend labels are readable only enlarged.
  t += "<style>\n"
       "body { margin: 8px; background: #202020; color: #e0e0e0; font: 14px sans-serif; }\n"
       "#picture { display: block; width: 640px; max-width: 100%; image-rendering: auto; background: #000; }\n"
       "#caption { margin: 6px 0; font-size: 18px; }\n"
       "#nav { margin: 4px 0; }\n"
       "#note { margin-left: 8px; color: #ffd080; }\n"
       "#info { margin: 4px 0; }\n"
       ".meta { margin: 4px 0; color: #a0a0a0; }\n"
       ".error { margin: 4px 0; color: #ff8080; }\n"
       "#strip { display: flex; flex-wrap: wrap; gap: 6px; margin-top: 8px; }\n"
       "#strip figure { margin: 0; padding: 2px; border: 2px solid transparent; }\n"
       "#strip figure.chosen { border-color: #ffd080; }\n"
       "#strip img { display: block; height: 72px; }\n"
       "#strip figcaption { font-size: 11px; color: #a0a0a0; }\n"
       "</style>\n</head>\n<body>\n";
  if (!s.latest) {
    t += "<p id=\"info\">waiting for the first frame</p>\n";
  } else {
    const PreviewFrame& f = *s.latest;
    const std::string caption = html_escape(frame_caption(f));
    // The query string makes each new picture a new URL, so the browser does not show a cached one.
    t += "<img id=\"picture\" src=\"latest.png?frame=" + std::to_string(f.frame) + "\" alt=\"" + caption +
         "\">\n";
    t += "<p id=\"caption\">" + caption + "</p>\n";
    // Stepping through the strip: the script shows these (a page without script has nothing to step).
    t += "<p id=\"nav\" hidden><button id=\"older\" type=\"button\">◀ older</button> "
         "<button id=\"newer\" type=\"button\">newer ▶</button> "
         "<button id=\"live\" type=\"button\">latest</button> (← →)"
         "<span id=\"note\" hidden></span></p>\n";
    t += "<p id=\"info\" data-frame=\"" + std::to_string(f.frame) + "\" data-step=\"" +
         std::to_string(f.step) + "\">latest: " + caption + " · written " + html_escape(utc_text(f.written)) +
         " · camera " + std::to_string(f.camera) + "</p>\n";
  }
  t += "<p class=\"meta\" id=\"counts\">previews: " + std::to_string(s.rendered) + " rendered, " +
       std::to_string(s.skipped) + " skipped (newer frames came first), " + std::to_string(s.failed) +
       " failed · " + html_escape(settings_text(s.settings)) + " · reloads every " + refresh + " s</p>\n";
  if (!s.last_error.empty())
    t += "<p class=\"error\" id=\"error\">last preview failed: " + html_escape(s.last_error) + "</p>\n";
  // Newest first. Each entry carries its frame, step and file for the script; without script a click
  // opens the picture.
  t += "<div id=\"strip\">\n";
  for (const auto& f : s.strip) {
    const std::string file = html_escape(strip_file(f)), caption = html_escape(frame_caption(f));
    t += "<figure data-frame=\"" + std::to_string(f.frame) + "\" data-step=\"" + std::to_string(f.step) +
         "\" data-file=\"" + file + "\"><a href=\"" + file + "\"><img src=\"" + file + "\" alt=\"" + caption +
         "\"></a><figcaption>" + caption + "</figcaption></figure>\n";
  }
  t += "</div>\n";
  std::string script = kPageScript;
  script.replace(script.find("REFRESH_S"), 9, refresh);
  t += "<script>" + script + "</script>\n</body>\n</html>\n";
  return t;
}

std::string preview_json(const PreviewState& s) {
  std::ostringstream t;
  t << "{\n";
  if (s.latest) {
    const PreviewFrame& f = *s.latest;
    t << "  \"frame\": " << f.frame << ",\n  \"step\": " << f.step << ",\n  \"camera\": " << f.camera
      << ",\n  \"written\": \"" << utc_text(f.written) << "\",\n  \"written_unix\": "
      << std::chrono::duration_cast<std::chrono::seconds>(f.written.time_since_epoch()).count() << ",\n";
  }
  t << "  \"rendered\": " << s.rendered << ",\n  \"skipped\": " << s.skipped
    << ",\n  \"failed\": " << s.failed << ",\n  \"last_error\": \"" << json_escape(s.last_error)
    << "\",\n  \"settings\": {\"width\": " << s.settings.width << ", \"height\": " << s.settings.height
    << ", \"quality\": " << s.settings.quality << ", \"antialias\": " << s.settings.antialias
    << ", \"photons\": " << (s.settings.photons ? "true" : "false") << "},\n  \"strip\": [";
  for (std::size_t i = 0; i < s.strip.size(); ++i)
    t << (i ? ", " : "") << "{\"frame\": " << s.strip[i].frame << ", \"step\": " << s.strip[i].step
      << ", \"file\": \"" << strip_file(s.strip[i]) << "\"}";
  t << "]\n}\n";
  return t.str();
}

PreviewRun preview_run(const PreviewFrame& f, const PreviewSettings& s) {
  const std::string cam = "Cam" + std::to_string(f.camera);
  PreviewRun r;
  r.scene = ".preview-" + cam + ".pov";
  r.picture = ".preview-" + cam + "_" + std::to_string(f.frame) + "." + std::to_string(getpid()) + ".tmp.png";
  r.argv = detail::povray_argv(RenderJob{f.frame, f.camera}, s, r.picture, r.scene);
  return r;
}

std::string render_preview(const std::string& out_dir, const PreviewFrame& f, const PreviewSettings& s,
                           std::string& png, const std::atomic<bool>* cancel) {
  const std::string cam = "Cam" + std::to_string(f.camera);
  if (!fs::exists(fs::path(out_dir) / (cam + ".pov"))) return "no " + cam + ".pov in " + out_dir;
  // The camera's scene as it is, then (photons off) a global photon spacing of 0: POV-Ray merges
  // global_settings, and with that spacing it shoots no photons whatever the scene asked for, targets of
  // the user's own resources too (povstream_photons, declared as for a render, switches only those a
  // scene tests).
  const PreviewRun run = preview_run(f, s);
  std::string wrapper = "// povstream's preview of " + cam + ".pov (written by --preview; safe to delete)\n";
  wrapper += "#version 3.7;\n#include " + scene::pov_string(cam + ".pov") + "\n";
  if (!s.photons) wrapper += "global_settings { photons { spacing 0 } }\n";
  try {
    scene::write_text_atomic(out_dir, run.scene, wrapper);
  } catch (const std::exception& e) {
    return e.what();  // the output is full or unwritable: this preview fails, the lane goes on
  }
  std::string error = detail::run_povray(out_dir, run.argv, run.picture, s.timeout, cancel).error;
  const std::string tmp = (fs::path(out_dir) / run.picture).string();
  if (error.empty()) {
    try {
      png = scene::read_file(tmp);
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
  }
  // With POV-Ray's state file for +C (continue) beside the picture: left behind when POV-Ray was stopped.
  detail::remove_temporary_png(tmp);
  return error;
}

PreviewLane::PreviewLane(std::string out_dir, PreviewOptions o)
    : out_(std::move(out_dir)), o_(std::move(o)), queue_(o_.newest_only) {
  std::error_code ec;
  const auto normal = [&](const std::string& p) {
    fs::path n = fs::weakly_canonical(fs::absolute(p), ec).lexically_normal();
    return n.has_filename() ? n : n.parent_path();  // "a/b/" as "a/b"
  };
  const fs::path dir = normal(o_.dir), out = normal(out_);
  if (dir == out || dir == out / "png")
    throw std::invalid_argument("--preview " + o_.dir + " is the output directory" +
                                std::string(dir == out ? "" : "'s png/") +
                                ": name a directory of its own (e.g. " + (out / "preview").string() + ")");
  fs::create_directories(fs::path(o_.dir) / "strip", ec);
  if (ec) throw std::runtime_error("cannot create the preview directory " + o_.dir + ": " + ec.message());
  // The strip of an earlier run would mix with this one's: its pictures go (only files named like ours).
  const std::regex ours("Cam[0-9]+_[0-9]+\\.png|\\..*\\.tmp.*");
  for (const auto& e : fs::directory_iterator(fs::path(o_.dir) / "strip", ec))
    if (std::regex_match(e.path().filename().string(), ours)) fs::remove(e.path(), ec);
  o_.strip = std::max<std::size_t>(o_.strip, 1);
  state_.settings = o_.settings;
  state_.refresh_s = o_.refresh_s;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    write_page();
  }
  thread_ = std::thread([this] { work(); });
}

PreviewLane::~PreviewLane() {
  close();
}

void PreviewLane::offer(const PreviewFrame& f) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closing_) return;
    queue_.push(f);
  }
  wake_.notify_one();
}

void PreviewLane::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) {
    thread_.join();
    final_page();
  }
}

void PreviewLane::cancel() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
    queue_.clear();
    cancel_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) {
    thread_.join();
    final_page();
  }
}

void PreviewLane::final_page() {
  // The counts as they ended (frames skipped after the last preview are in no page yet).
  std::lock_guard<std::mutex> lock(mutex_);
  try {
    write_page();
  } catch (const std::exception& e) {
    spdlog::error("preview page not written to {}: {}", o_.dir, e.what());
  }
}

bool PreviewLane::idle() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return queue_.empty() && !busy_;
}

std::uint64_t PreviewLane::rendered() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_.rendered;
}
std::uint64_t PreviewLane::skipped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return queue_.skipped();
}
std::uint64_t PreviewLane::failed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return state_.failed;
}

void PreviewLane::work() {
  for (;;) {
    PreviewFrame f;
    std::uint64_t skipped = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      busy_ = false;
      wake_.wait(lock, [&] { return closing_ || !queue_.empty(); });
      if (cancel_ || queue_.empty()) return;
      f = *queue_.pop(&skipped);
      busy_ = true;
    }
    if (skipped > 0)
      spdlog::info(
          "preview: frame {} (step {}), skipping {} older frame(s) that came while a preview rendered",
          f.frame, f.step, skipped);
    std::string png;
    const std::string error = render_preview(out_, f, o_.settings, png, &cancel_);
    if (cancel_) return;
    if (error.empty()) {
      try {
        publish(f, png);
        continue;
      } catch (const std::exception& e) {
        spdlog::error("preview of frame {} not written to {}: {}", f.frame, o_.dir, e.what());
        std::lock_guard<std::mutex> lock(mutex_);
        ++state_.failed;
        state_.last_error = e.what();
        continue;
      }
    }
    spdlog::error("preview of camera {} frame {} failed: {}", f.camera, f.frame, error);
    std::lock_guard<std::mutex> lock(mutex_);
    ++state_.failed;
    state_.last_error = "frame " + std::to_string(f.frame) + ": " + error;
    try {
      write_page();
    } catch (const std::exception& e) {
      spdlog::error("preview page not written to {}: {}", o_.dir, e.what());
    }
  }
}

void PreviewLane::publish(const PreviewFrame& f, const std::string& png) {
  // The strip picture first, then latest.png, then the pages that name them: whatever a reader loads,
  // the files it names are complete.
  const fs::path dir(o_.dir);
  scene::write_file_atomic((dir / strip_file(f)).string(), png.data(), png.size());
  scene::write_file_atomic((dir / "latest.png").string(), png.data(), png.size());
  std::lock_guard<std::mutex> lock(mutex_);
  state_.latest = f;
  auto& strip = state_.strip;
  for (auto it = strip.begin(); it != strip.end();)  // the same frame again: one place in the strip
    it = strip_file(*it) == strip_file(f) ? strip.erase(it) : std::next(it);
  strip.push_front(f);
  while (strip.size() > o_.strip) {
    std::error_code ec;
    fs::remove(dir / strip_file(strip.back()), ec);
    strip.pop_back();
  }
  ++state_.rendered;
  state_.last_error.clear();
  write_page();
  spdlog::debug("preview of frame {} (step {}) in {}", f.frame, f.step, o_.dir);
}

void PreviewLane::write_page() {
  state_.skipped = queue_.skipped();
  scene::write_text_atomic(o_.dir, "latest.json", preview_json(state_));
  scene::write_text_atomic(o_.dir, "index.html", preview_page(state_));
}

}  // namespace povstream::server
