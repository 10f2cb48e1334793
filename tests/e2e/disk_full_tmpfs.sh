#!/usr/bin/env bash
# A real full disk: the output directory is a 16 MiB tmpfs, mounted in a user and mount namespace of its
# own (unshare -rm: no privileges needed, nothing seen outside), the server and lbm-mini run inside it.
# After 2 frames the test fills the tmpfs to the last page (a dot file, so the reader does not look at
# it), and deletes it once the server has lost 10 frames: the assertions of disk_lib.sh (the error with
# the file and "No space left on device", every frame acknowledged, writing resumed by itself, the
# frames after it whole and rendered by POV-Ray, no partial file seen by the reader). Skipped (77) where
# the namespace cannot be made.
if [[ "${1:-}" != --inner ]]; then
  if ! why=$(unshare -rm sh -c 'd=$(mktemp -d) && mount -t tmpfs -o size=1m tmpfs "$d" && umount "$d" && rmdir "$d"' 2>&1); then
    echo "SKIP: cannot mount a tmpfs in a user and mount namespace (unshare -rm): $why"
    exit 77
  fi
  exec unshare -rm bash "$0" --inner "$@"
fi
shift
source "$(dirname "$0")/lib.sh"
FAULTLIB="${2:?usage: $0 BIN_DIR FAULTFS_LIB READER}"
READER="${3:?usage: $0 BIN_DIR FAULTFS_LIB READER}"
source "$HERE/disk_lib.sh"

out="$WORK/full/out"
mkdir -p "$out"
mount -t tmpfs -o size=16m tmpfs "$out" || fail "cannot mount the tmpfs"
fault_on() {
  dd if=/dev/zero of="$out/.filler" bs=1M > /dev/null 2>&1 || true
  dd if=/dev/zero of="$out/.filler" bs=4k oflag=append conv=notrunc > /dev/null 2>&1 || true
  echo "filled: $(df -k --output=avail "$out" | tail -1) KiB left"
}
fault_off() { rm -f "$out/.filler"; }

outage_run full mid "No space left on device"
((RESUMED > 10)) || fail "the outage began before frame 2"
umount "$out"
echo "PASS"
