#!/usr/bin/env bash
# deploy/run-gallery.sh on the porous demo at 160x90 into a private directory, with a copy of the README:
# the picture is written at that size, gallery.json records it (frame, step, camera, settings, seconds,
# command) and the copy's gallery block shows it, and gallery.py check passes on the result. The checkout's
# README and docs/images/gallery are not touched.
source "$(dirname "$0")/../e2e/lib.sh"
src="${2:?usage: $0 BIN_DIR SOURCE_DIR}"
py=/usr/bin/python3
cp "$src/README.md" "$WORK/README.md"
# What the checkout holds of the gallery, before and after.
fingerprint() { { cat "$src/README.md"; cat "$src"/docs/images/gallery/* 2> /dev/null || true; } | md5sum; }
before=$(fingerprint)
GALLERY_SIZE=160x90 GALLERY_OUT="$WORK/gallery" GALLERY_README="$WORK/README.md" GALLERY_DEMOS=porous \
  GALLERY_WORK="$WORK/work" GALLERY_THREADS=2 POVSTREAM_BIN="$BIN" "$src/deploy/run-gallery.sh" > "$WORK/run.log" 2>&1 ||
  { cat "$WORK/run.log"; fail "run-gallery.sh failed"; }
[[ $(fingerprint) == "$before" ]] ||
  fail "the checkout's README or gallery changed"
[[ $(ls "$WORK/gallery") == "$(printf 'gallery.json\nporous.png')" ]] || fail "written: $(ls "$WORK/gallery")"
"$py" - "$WORK/gallery/gallery.json" "$WORK/gallery/porous.png" << 'PY' || fail "gallery.json: $(cat "$WORK/gallery/gallery.json")"
import json, struct, sys
pics = json.load(open(sys.argv[1]))["pictures"]
assert len(pics) == 1, pics
p = pics[0]
want = {"demo": "porous", "case": "solver-mini/cases/porous.prm", "camera": 1, "frame": 2, "step": 600,
        "size": "160x90", "antialias": 0.3, "area_lights": 5, "threads": 2, "command": "make demo-porous",
        "picture": "porous.png"}
for k, v in want.items():
    assert p[k] == v, (k, p[k], v)
assert 0 < p["render_seconds"] < 300, p["render_seconds"]
assert p["render_command"].startswith("povstream render ") and "--area-lights 5" in p["render_command"] \
    and "--size 160x90" in p["render_command"] and "--frames 2 --camera 1" in p["render_command"], p
d = open(sys.argv[2], "rb").read(24)
assert d[:8] == b"\x89PNG\r\n\x1a\n" and struct.unpack(">II", d[16:24]) == (160, 90)
PY
block=$(sed -n '/<!-- gallery: generated/,/<!-- \/gallery -->/p' "$WORK/README.md")
grep -q '<img src="gallery/porous.png" width="240" alt="porous medium">' <<< "$block" || fail "block: $block"
grep -Eq "camera 1, frame 2 \(step 600\): .*rendered in [0-9a-z ]+ s at 160×90, antialias 0.3, 5×5 area lights, 2 threads" <<< "$block" ||
  fail "block: $block"
"$py" "$src/deploy/gallery.py" check "$WORK/gallery/gallery.json" "$WORK/README.md" --size 160x90 ||
  fail "gallery.py check on the small run"
# The rest of the README copy is the checkout's.
diff <(sed '/<!-- gallery: generated/,/<!-- \/gallery -->/d' "$src/README.md") \
  <(sed '/<!-- gallery: generated/,/<!-- \/gallery -->/d' "$WORK/README.md") || fail "the README copy changed outside the block"
echo "PASS"
