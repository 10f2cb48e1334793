#!/usr/bin/env bash
# Disk full and unwritable output, injected: tests/support/faultfs.c (LD_PRELOAD into the real server
# only) makes every write under the output directory fail while a control file exists. Two real runs
# of lbm-mini (200 frames, 2 ranks) through `povstream serve --preview`, with a reader polling the output:
#   ENOSPC in the middle of the run (df3s, includes, the manifest, the preview's pictures fail);
#   EACCES from before the first frame on everything but dat/ (the run's static scene fails: Cam0.pov,
#   Globals.inc, then each frame's commit; the data files it had written are removed).
# Each time the server says so once with the file and the errno text, summarises, keeps acknowledging
# every frame, writes again by itself when the directory is writable, and no partial file is ever visible
# (disk_lib.sh has the assertions).
source "$(dirname "$0")/lib.sh"
FAULTLIB="${2:?usage: $0 BIN_DIR FAULTFS_LIB READER}"
READER="${3:?usage: $0 BIN_DIR FAULTFS_LIB READER}"
source "$HERE/disk_lib.sh"
reader_fails_on_partial

CONTROL="$WORK/fault-on"
fault_on() { touch "$CONTROL"; }
fault_off() { rm -f "$CONTROL"; }

SERVER_ENV=(LD_PRELOAD="$FAULTLIB" FAULTFS_DIR="$WORK/enospc/out" FAULTFS_CONTROL="$CONTROL" FAULTFS_ERRNO=ENOSPC)
outage_run enospc mid "No space left on device"
((RESUMED > 10)) || fail "enospc: the outage began before frame 2"

# Everything but dat/: each frame's data files are written, its commit fails (the static scene first),
# and what it wrote is removed again.
SERVER_ENV=(LD_PRELOAD="$FAULTLIB" FAULTFS_DIR="$WORK/eacces/out" FAULTFS_EXCEPT="$WORK/eacces/out/dat"
  FAULTFS_CONTROL="$CONTROL" FAULTFS_ERRNO=EACCES)
outage_run eacces start "Permission denied"
grep -Eq "frame 0 lost: cannot create temporary file for $WORK/eacces/out/(Cam0\.pov|Globals\.inc): Permission denied" \
  "$WORK/eacces/server.log" || fail "eacces: frame 0 was not lost to the static scene"
((RESUMED == LOST)) || fail "eacces: writing resumed at frame $RESUMED after $LOST lost: frames before the outage?"
echo "PASS"
