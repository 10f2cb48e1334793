"""Drives the preview page (tests/e2e/preview_browse.sh) in headless Chromium through Selenium.

usage: preview_browse.py PREVIEW_DIR WORK RELOAD_DIR "BAR_X0 BAR_X1 BAR_Y0 BAR_Y1"

PREVIEW_DIR is a finished `serve --preview` directory, WORK holds on.png and off.png (its latest frame
rendered as the preview lane does, with and without the overlay), RELOAD_DIR a `render --preview` directory
whose page reloads itself every second; the bar is the legend's, in screen coordinates (0..1, y up).
Waits only on conditions of the page (WebDriverWait), never for a fixed time.
"""
import io
import json
import sys

import numpy as np
from PIL import Image
from selenium import webdriver
from selenium.common.exceptions import JavascriptException, StaleElementReferenceException, WebDriverException
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys
from selenium.webdriver.support.ui import WebDriverWait

prev, work, reload_dir, bar_text = sys.argv[1:5]
latest = json.load(open(prev + "/latest.json"))
strip = latest["strip"]  # newest first, the latest included
W, H = latest["settings"]["width"], latest["settings"]["height"]
print(f"latest frame {latest['frame']}, strip {[e['frame'] for e in strip]}, previews {W}x{H}")
# `render --preview` previews every frame: all of them are in the strip (12 kept by default).
if len(strip) < 3 or len(strip) != latest["rendered"]:
    sys.exit(f"FAIL: {len(strip)} previews in the strip of {latest['rendered']} rendered; every one, 3 or more, "
             "is needed to step through it")


def fail(what):
    sys.exit("FAIL: " + what)


def rgb(png_bytes_or_path):
    src = io.BytesIO(png_bytes_or_path) if isinstance(png_bytes_or_path, bytes) else png_bytes_or_path
    return np.asarray(Image.open(src).convert("RGB"), dtype=np.int16)


def shown(driver):
    """The big picture's pixels as the page shows them, brought back to the preview's size (the page draws
    it 640 px wide: twice 320)."""
    el = driver.find_element(By.ID, "picture")
    img = Image.open(io.BytesIO(el.screenshot_as_png)).convert("RGB")
    if img.size != (640, 640 * H // W):
        fail(f"the picture is shown {img.size[0]}x{img.size[1]}, not 640 px wide")
    return np.asarray(img.resize((W, H), Image.BOX), dtype=np.int16)


def mean_diff(a, b):
    return float(np.abs(a - b).mean())


# --- the browser ---------------------------------------------------------------------------------------
options = webdriver.ChromeOptions()
options.binary_location = "/usr/bin/chromium"
for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1000,1000", "--hide-scrollbars",
          "--force-device-scale-factor=1", f"--user-data-dir={work}/chromium-profile"):
    options.add_argument(a)
driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver", log_path=f"{work}/chromedriver.log"),
                          options=options)
wait = WebDriverWait(driver, 30, ignored_exceptions=(StaleElementReferenceException, JavascriptException))

# The page's state in one script run: the picture's src (as written) and whether it is loaded, the
# caption, the note, the marked thumbnails, the fragment, the buttons.
STATE = """
var p = document.getElementById("picture"), n = document.getElementById("note");
return {src: p.getAttribute("src"), loaded: p.complete && p.naturalWidth > 0,
        caption: document.getElementById("caption").textContent,
        note: n.hidden ? "" : n.textContent, hash: location.hash,
        chosen: Array.prototype.map.call(document.querySelectorAll("#strip figure.chosen"),
                                          function (f) { return f.dataset.frame; }),
        older: !document.getElementById("older").disabled, newer: !document.getElementById("newer").disabled,
        live: !document.getElementById("live").disabled, mark: window.povstreamMark === 1};
"""


def state():
    return driver.execute_script(STATE)


def expect(i, how, live=False):
    """Strip entry i (0: the latest) is shown; its pixels are the strip picture's."""
    e = strip[i]
    src = f"latest.png?frame={latest['frame']}" if live else e["file"]
    try:
        wait.until(lambda d: (lambda s: s["src"] == src and s["loaded"])(state()))
    except WebDriverException:
        fail(f"{how}: the picture is not {src} (the page has {state()})")
    # The picture decoded before the screenshot.
    driver.execute_async_script(
        "var done = arguments[arguments.length - 1];"
        "document.getElementById('picture').decode().then(function () { done(1); }, function () { done(0); });")
    s = state()
    caption = f"frame {e['frame']} · step {e['step']}"
    problems = []
    if s["caption"] != caption:
        problems.append(f"caption {s['caption']!r}, not {caption!r}")
    if s["chosen"] != [str(e["frame"])]:
        problems.append(f"marked thumbnails {s['chosen']}, not [{e['frame']}]")
    if live != (s["hash"] in ("", "#")):
        problems.append(f"fragment {s['hash']!r}")
    if not live and s["hash"] != f"#frame={e['frame']}":
        problems.append(f"fragment {s['hash']!r}, not #frame={e['frame']}")
    if (i > 0) != ("older frame" in s["note"]):
        problems.append(f"the note says {s['note']!r}")
    if s["older"] != (i < len(strip) - 1) or s["newer"] != (not live) or s["live"] != (not live):
        problems.append(f"buttons older/newer/latest enabled: {s['older']}/{s['newer']}/{s['live']}")
    # The pixels: the strip picture's, and nearer to it than to any other of the strip (the stamp tells
    # the frames apart).
    px = shown(driver)
    diffs = [mean_diff(px, rgb(f"{prev}/{o['file']}")) for o in strip]
    if diffs[i] > 3 or min(range(len(strip)), key=lambda k: diffs[k]) != i:
        problems.append(f"the pixels shown differ from {e['file']} by {diffs[i]:.2f} of 255 on average "
                        f"(from each strip picture: {[round(d, 2) for d in diffs]})")
    print(f"{how}: {src}, '{caption}', pixels within {diffs[i]:.2f} of 255"
          + (f", note '{s['note']}'" if s["note"] else ""))
    if problems:
        fail(f"{how}: " + "; ".join(problems))


try:
    driver.get(f"file://{prev}/index.html")
    expect(0, "opened", live=True)

    # --- the legend ------------------------------------------------------------------------------------
    on, off = rgb(f"{work}/on.png"), rgb(f"{work}/off.png")
    x0, x1, y0, y1 = (float(v) for v in bar_text.split())
    c0, c1 = int(np.ceil(x0 * W)) + 1, int(x1 * W) - 1  # the bar, a pixel inside its edges
    r0, r1 = int(np.ceil((1 - y1) * H)) + 1, int((1 - y0) * H) - 1

    def legend_shown(px, name):
        """The legend is in px where the picture without the overlay has none: many pixels differ at the
        right edge, the bar's area is the bar (not the scene behind it), and the bar's colours go from one
        end of the colour map to the other."""
        differ = np.abs(px - off).max(axis=2) > 24
        right = int(differ[:, W * 2 // 3:].sum())
        bar = differ[r0:r1, c0:c1].mean()
        column = px[r0:r1, (c0 + c1) // 2]
        ramp = int(np.abs(column[0] - column[-1]).max())
        steps = np.abs(np.diff(column, axis=0)).max()
        print(f"{name}: {right} pixels of the right third differ from the picture without the overlay; "
              f"{bar:.0%} of the bar's columns {c0}..{c1} rows {r0}..{r1}; the bar goes from {column[0]} "
              f"at the top to {column[-1]} at the bottom (largest step {steps})")
        return right > 0.01 * W * H and bar > 0.9 and ramp > 80 and steps < ramp / 3

    if not legend_shown(shown(driver), "the page"):
        fail("the page's picture does not show the legend")
    if legend_shown(off, "(the picture without the overlay)"):
        fail("the legend check passes on the picture without the overlay: it checks nothing")
    if mean_diff(rgb(f"{prev}/latest.png"), on) > 0.5:
        fail("latest.png is not the frame as POV-Ray renders it with the overlay")

    # --- stepping back through the strip ---------------------------------------------------------------
    for i in range(1, len(strip)):
        driver.find_element(By.ID, "older").click()
        expect(i, f"◀ older × {i}")
    oldest = len(strip) - 1
    driver.find_element(By.ID, "newer").click()
    expect(oldest - 1, "newer ▶")
    ActionChains(driver).send_keys(Keys.ARROW_LEFT).perform()
    expect(oldest, "← key")
    ActionChains(driver).send_keys(Keys.ARROW_RIGHT).perform()
    expect(oldest - 1, "→ key")
    driver.find_element(By.CSS_SELECTOR, f"#strip figure[data-frame='{strip[1]['frame']}'] a").click()
    expect(1, "a click on the second thumbnail")
    driver.execute_script("window.povstreamMark = 1;")
    driver.refresh()
    wait.until(lambda d: not state()["mark"])  # a new page
    expect(1, "after a reload")
    driver.find_element(By.ID, "live").click()
    expect(0, "latest", live=True)
    driver.find_element(By.CSS_SELECTOR, f"#strip figure[data-frame='{strip[oldest]['frame']}'] a").click()
    expect(oldest, "a click on the oldest thumbnail")
    ActionChains(driver).send_keys(Keys.ARROW_LEFT).perform()  # nothing older: it stays
    expect(oldest, "← at the oldest")
    driver.find_element(By.CSS_SELECTOR, f"#strip figure[data-frame='{strip[0]['frame']}'] a").click()
    expect(0, "a click on the newest thumbnail", live=True)

    # --- the page's own reload, and a frame that has left the strip ------------------------------------
    reload_strip = json.load(open(reload_dir + "/latest.json"))["strip"]
    kept = [e["frame"] for e in reload_strip]
    if kept != [5, 4, 3]:
        fail(f"render --preview-strip 3 kept {kept}, not frames 5, 4 and 3")
    url = f"file://{reload_dir}/index.html"
    driver.get(url + "#frame=4")
    wait.until(lambda d: state()["src"] == "strip/Cam0_4.png")
    driver.execute_script("window.povstreamMark = 1;")
    try:  # reloaded by itself (no mark), frame 4 still chosen
        wait.until(lambda d: (lambda s: not s["mark"] and s["hash"] == "#frame=4" and
                              s["src"] == "strip/Cam0_4.png" and s["caption"].startswith("frame 4 · "))(state()))
    except WebDriverException:
        fail(f"the page did not reload itself keeping #frame=4 (it has {state()})")
    print("the page reloaded itself and still shows frame 4")
    driver.get(url + "#frame=1")
    try:
        wait.until(lambda d: (lambda s: s["src"] == "strip/Cam0_3.png" and "frame 1 has left the strip" in
                              s["note"] and s["chosen"] == ["3"])(state()))
    except WebDriverException:
        fail(f"#frame=1, no longer in the strip, does not show the oldest kept, frame 3 (the page has {state()})")
    print(f"#frame=1: frame 3 shown, the note says '{state()['note']}'")
finally:
    driver.quit()
print("the page shows the legend and steps through the strip")
