#!/usr/bin/env bash
# gallery.py check on copies of README.md and the gallery: passes on the committed ones, fails (exit 1,
# naming the cause) on a block edited by hand, a missing picture and a picture of another size.
set -euo pipefail
py="${1:?usage: $0 PYTHON SOURCE_DIR}"
src="${2:?usage: $0 PYTHON SOURCE_DIR}"
WORK="$(mktemp -d /tmp/povstream-gallery.XXXXXX)"
trap 'rm -rf "$WORK"' EXIT
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
mkdir -p "$WORK/docs/images"
cp "$src/README.md" "$WORK/"
cp -r "$src/docs/images/gallery" "$WORK/docs/images/"
g="$WORK/docs/images/gallery"
check() { "$py" "$src/deploy/gallery.py" check "$g/gallery.json" "$WORK/README.md" --size 1280x720 > "$WORK/out.txt" 2>&1; }
# expect_failure PATTERN: the check fails with exit 1 and says PATTERN.
expect_failure() {
  local rc=0
  check || rc=$?
  [[ $rc == 1 ]] && grep -q -- "$1" "$WORK/out.txt" || { cat "$WORK/out.txt"; fail "expected exit 1 and '$1', got $rc"; }
  echo "ok: $(head -1 "$WORK/out.txt")"
}
check || { cat "$WORK/out.txt"; fail "the committed gallery does not pass"; }

# A render time typed over in the block.
cp "$WORK/README.md" "$WORK/README.orig"
sed -i '/<!-- gallery: generated/,/<!-- \/gallery -->/ s/rendered in [0-9]* s/rendered in 1 s/' "$WORK/README.md"
cmp -s "$WORK/README.md" "$WORK/README.orig" && fail "the edit did not change the block"
expect_failure "gallery block is not what"
cp "$WORK/README.orig" "$WORK/README.md"
# No block at all.
sed -i '/<!-- gallery: generated/,/<!-- \/gallery -->/d' "$WORK/README.md"
expect_failure "has no gallery block"
cp "$WORK/README.orig" "$WORK/README.md"

# A picture missing, then one of another size.
first=$(ls "$g"/*.png | head -1)
mv "$first" "$WORK/keep.png"
expect_failure "$(basename "$first") is missing"
"$py" -c "
import struct, sys, zlib
w, h = 640, 360
raw = b''.join(b'\0' + b'\0' * 3 * w for _ in range(h))
chunk = lambda t, d: struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d))
open(sys.argv[1], 'wb').write(b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 2, 0, 0, 0))
                               + chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b''))" "$first"
expect_failure "is 640x360"
mv "$WORK/keep.png" "$first"
check || { cat "$WORK/out.txt"; fail "the restored gallery does not pass"; }
echo "PASS"
