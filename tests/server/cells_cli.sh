#!/usr/bin/env bash
# `povstream cells`: a raw voxel file to an include of boxes. Usage errors (a missing or wrongly sized
# --in too, as for df3 and mesh) exit 2 with the cause, and the include it writes renders in the real
# POV-Ray exactly as the one with one box per cell (u8, u16 and u32 fields, several flag values, the
# wireframe).
#   cells_cli.sh POVSTREAM POVRAY
source "$(dirname "$0")/../config/cli_lib.sh"
POVSTREAM="$1"
POVRAY="$2"
cd "$WORK"

# A 12x10x6 field: values 0, 256 (a block straddling a random part), 512 (a wall), 7 (scattered).
python3 - <<'PY'
import random, struct
random.seed(3)
X, Y, Z = 12, 10, 6
v = []
for z in range(Z):
    for y in range(Y):
        for x in range(X):
            c = 0
            if 2 <= x <= 7 and 1 <= y <= 6 and z <= 3: c = 256
            elif y == 9 and z <= 2: c = 512
            elif random.random() < 0.3: c = 7
            v.append(c)
open("f16.raw", "wb").write(struct.pack("<%dH" % len(v), *v))
open("f32.raw", "wb").write(struct.pack("<%dI" % len(v), *v))
open("f8.raw", "wb").write(bytes(min(c, 255) if c < 256 else (1 if c == 256 else 2) for c in v))
PY

expect 0 "Turn a raw voxel file" "$POVSTREAM" cells --help
expect 2 "--type must be u8, u16 or u32, not 'f32'" "$POVSTREAM" cells --in f8.raw --dims 12,10,6 --type f32 --flag 1 --out a.inc
expect 2 "dims must be X,Y,Z" "$POVSTREAM" cells --in f8.raw --dims 12,10 --flag 1 --out a.inc
expect 2 "--flag: '300' is not a value 0..255" "$POVSTREAM" cells --in f8.raw --dims 12,10,6 --flag 1,300 --out a.inc
expect 2 "--flag: 'x' is not a value" "$POVSTREAM" cells --in f8.raw --dims 12,10,6 --type u16 --flag x --out a.inc
expect 2 "--in: nope.raw does not exist" "$POVSTREAM" cells --in nope.raw --dims 12,10,6 --flag 1 --out a.inc
expect 2 "--in: \. is a directory, not a regular file" "$POVSTREAM" cells --in . --dims 12,10,6 --flag 1 --out a.inc
expect 2 "--in: f16.raw has 1440 bytes; --dims 12,10,6 of u8 needs 720" \
  "$POVSTREAM" cells --in f16.raw --dims 12,10,6 --flag 1 --out a.inc
[[ ! -e a.inc ]] || failed "a refused command wrote a.inc"

# The same cells from every value type; merged is far fewer objects than per cell.
expect 0 "m8.inc: [0-9]+ objects \([0-9]+ boxes\) for 180 of 720 cells" \
  "$POVSTREAM" cells --in f8.raw --dims 12,10,6 --flag 1,2 --out m8.inc
expect 0 "^time: build [0-9.]+ s .*memcpy of the raw field" \
  "$POVSTREAM" cells --in f16.raw --dims 12,10,6 --type u16 --flag 256,512 --out m16.inc
expect 0 "for 180 of 720 cells" "$POVSTREAM" cells --in f32.raw --dims 12,10,6 --type u32 --flag 512,256 --out m32.inc
expect 0 "c16.inc: 180 objects \(180 boxes\) for 180 of 720 cells" \
  "$POVSTREAM" cells --in f16.raw --dims 12,10,6 --type u16 --flag 256,512 --out c16.inc --merge off
expect 0 "wireframe cylinders" "$POVSTREAM" cells --in f16.raw --dims 12,10,6 --type u16 --flag 7 --out w.inc --wireframe
expect 0 "wireframe cylinders" "$POVSTREAM" cells --in f16.raw --dims 12,10,6 --type u16 --flag 7 --out wc.inc \
  --wireframe --merge off
# --bits: the server's rule for bit flags (every bit of V set). Value 7 has bits 1, 2 and 4; 256 and 512 none.
n7=$(python3 -c "import struct; v=struct.unpack('<720H', open('f16.raw','rb').read()); print(sum(c == 7 for c in v))")
expect 0 "for $n7 of 720 cells" "$POVSTREAM" cells --in f16.raw --dims 12,10,6 --type u16 --flag 2 --bits --out b.inc
expect 0 "for 0 of 720 cells" "$POVSTREAM" cells --in f16.raw --dims 12,10,6 --type u16 --flag 2 --out b.inc
expect 0 "for 144 of 720 cells" "$POVSTREAM" cells --in f16.raw --dims 12,10,6 --type u16 --flag 256 --bits --out b.inc
boxes() { grep -c '^box{' "$1" || true; }
[[ $(boxes m8.inc) -lt 40 ]] || failed "m8.inc has $(boxes m8.inc) boxes for 180 cells"
grep '^box{' m8.inc > m8.body; grep '^box{' m16.inc > m16.body; grep '^box{' m32.inc > m32.body
cmp -s m8.body m16.body && cmp -s m16.body m32.body || failed "u8, u16 and u32 give different includes"

render() {  # render INC PPM
  printf '#version 3.7;\nglobal_settings { assumed_gamma 1.0 }\nbackground { rgb <0.2,0.3,0.5> }\ncamera { location <-4, 14, -6> look_at <6, 1, 5> }\nlight_source { <-50, 200, -100> color rgb 1 }\n#include "%s"\n' "$1" > "$1.pov"
  "$POVRAY" -D "+I$1.pov" "+O$2" +FP +W100 +H80 -A > "$1.log" 2>&1 || failed "povray failed on $1: $(tail -5 "$1.log")"
  sed '1,/^255$/d' "$2" > "$2.pixels"  # the header carries the render date
}
render m16.inc m.ppm
render c16.inc c.ppm
render w.inc w.ppm
render wc.inc wc.ppm
[[ -s m.ppm.pixels ]] || failed "no picture"
cmp -s m.ppm.pixels c.ppm.pixels || failed "merged and per-cell pictures differ"
cmp -s w.ppm.pixels wc.ppm.pixels || failed "merged and per-cell pictures with wireframe differ"
cmp -s m.ppm.pixels w.ppm.pixels && failed "the wireframe picture is the same as without"
finish
