#!/usr/bin/env bash
# CURVE end to end: keys made by `povstream keygen`; a server with --key and --allow on loopback; at the
# same time an allowed lbm-mini run (keys in its povray block) streams and is written and rendered, while
# a client with an unknown key, a plaintext client and a client with the wrong server key are refused,
# logged and counted, and nothing of theirs reaches the server. A non-loopback bind without keys exits 2.
source "$(dirname "$0")/lib.sh"
fail() {  # with the logs: a failure here is about what the server and the clients said
  for f in "$WORK"/out.log "$WORK"/stranger.log "$WORK"/plain.log "$WORK"/wrongkey.log "$WORK"/solver.log; do
    [[ -f "$f" ]] && { echo "== $f"; tail -n 30 "$f"; }
  done
  echo "FAIL: $*" >&2
  exit 1
}
keys="$WORK/keys"
"$BIN/povstream" keygen --out "$keys/server" > "$WORK/keygen.log" || fail "keygen failed"
"$BIN/povstream" keygen --out "$keys/rank" > /dev/null
"$BIN/povstream" keygen --out "$keys/stranger" > /dev/null
[[ $(stat -c %a "$keys/server.key") == 600 ]] || fail "server.key is not mode 0600"
if "$BIN/povstream" keygen --out "$keys/server" 2> "$WORK/again.log"; then fail "keygen overwrote server.key"; fi
grep -q "exists; not overwritten (--force replaces it)" "$WORK/again.log" || fail "keygen's refusal: $(cat "$WORK/again.log")"
"$BIN/povstream" keygen --out "$keys/spare" > /dev/null && "$BIN/povstream" keygen --out "$keys/spare" --force > /dev/null ||
  fail "keygen --force did not replace the keys"
server_pub=$(cut -c1-40 "$keys/server.pub")
grep -qF "public key: $server_pub" "$WORK/keygen.log" || fail "keygen did not print the public key"
{
  echo "# the solver's ranks"
  cat "$keys/rank.pub"
} > "$WORK/clients.allow"

# Refused before binding: not loopback and no keys; half a key pair; a broken allow-list (file:line).
expect_usage() {  # expect_usage MESSAGE ARGS...
  local msg="$1" rc=0
  shift
  "$BIN/povstream" serve --out "$WORK/never" "$@" > "$WORK/usage.log" 2>&1 || rc=$?
  [[ $rc == 2 ]] || { cat "$WORK/usage.log"; fail "serve $* exited $rc, not 2"; }
  grep -qF -- "$msg" "$WORK/usage.log" || { cat "$WORK/usage.log"; fail "serve $*: no '$msg'"; }
}
expect_usage "is not a loopback address" --listen "tcp://0.0.0.0:*"
expect_usage "needs --allow FILE" --key "$keys/server.key"
expect_usage "--insecure contradicts --key" --insecure --key "$keys/server.key" --allow "$WORK/clients.allow"
printf '# ok\n%s\nnot-a-key\n' "$server_pub" > "$WORK/bad.allow"
expect_usage "$WORK/bad.allow:3: 'not-a-key' is not a public key" --key "$keys/server.key" --allow "$WORK/bad.allow"
expect_usage "$keys/server.pub:1: a bare key" --key "$keys/server.pub" --allow "$WORK/clients.allow"
[[ ! -e "$WORK/never" ]] || fail "a refused serve created its output directory"
# --insecure binds anywhere, with a warning (port * : the system picks a free one).
"$BIN/povstream" serve --listen "tcp://0.0.0.0:*" --insecure --out "$WORK/insecure" > "$WORK/insecure.log" 2>&1 &
insecure=$!
SERVERS+=("$insecure")
wait_for 60 "the --insecure server's listening line" grep -q "listening on tcp://0.0.0.0:" "$WORK/insecure.log"
grep -q "insecure: tcp://0.0.0.0:\* is plaintext and not loopback" "$WORK/insecure.log" || { cat "$WORK/insecure.log"; fail "no --insecure warning"; }
kill "$insecure"
wait "$insecure" || fail "the --insecure server did not stop cleanly"

# The allowed run: its povray block names the server's key (quoted: Z85 has braces and slashes) and its
# key file, relative to the parameter file.
mkdir -p "$WORK/case"
cp "$HERE/cases/Densities.dat" "$WORK/case/"
cp "$keys/rank.key" "$WORK/case/rank.key"
# (awk, not sed: a Z85 key may hold '&', which sed's replacement would expand.)
awk -v key="$server_pub" '{ print } /^povray \{/ { print "  server_key \"" key "\";"; print "  client_key rank.key;" }' \
  "$HERE/cases/canal-small.prm" > "$WORK/case/canal.prm"
grep -qF "server_key \"$server_pub\";" "$WORK/case/canal.prm" || fail "could not write the case"

ep=$(free_endpoint)
out="$WORK/out"
start_server "$ep" "$out" --key "$keys/server.key" --allow "$WORK/clients.allow" --render local --size 80x60
wait_for 60 "the server's listening line" grep -q "listening on" "$out.log"
grep -qF "CURVE: server key $keys/server.key (public $server_pub), 1 client key(s) allowed" "$out.log" ||
  { cat "$out.log"; fail "the server does not say it uses CURVE"; }

# The refused clients run beside the allowed one: an unknown key (the environment wins over the block),
# plaintext (no keys), and the right client key with the wrong server key.
POVSTREAM_CLIENT_KEY="$keys/stranger.key" run_solver 1 "$ep" "$WORK/case/canal.prm" --steps 3000 > "$WORK/stranger.log" 2>&1 &
stranger=$!
run_solver 1 "$ep" "$HERE/cases/canal-small.prm" --steps 3000 > "$WORK/plain.log" 2>&1 &
plain=$!
POVSTREAM_SERVER_KEY=$(cut -c1-40 "$keys/stranger.pub") run_solver 1 "$ep" "$WORK/case/canal.prm" --steps 3000 > "$WORK/wrongkey.log" 2>&1 &
wrongkey=$!
# All three are being refused before the allowed run starts, and go on being refused while it runs.
wait_for 120 "the unknown key's refusal" grep -q "its key is not in the allow-list" "$out.log"
# A plaintext client is refused at its greeting; under load it may hang up first, having seen CURVE's.
plain_refused="it does not use CURVE\|it closed the connection during the handshake"
wait_for 120 "the plaintext client's refusal" grep -q "$plain_refused" "$out.log"
wait_for 120 "the wrong server key's refusal" grep -q "its CURVE handshake does not decrypt" "$out.log"
run_solver 2 "$ep" "$WORK/case/canal.prm" > "$WORK/solver.log" 2>&1 || { cat "$WORK/solver.log"; fail "the allowed solver failed"; }
wait_server "$SERVER_PID" 180
wait "$stranger" "$plain" "$wrongkey" || true
cat "$out.log"

grep -q "adaptor rank 0\] closed: 6 frames produced, 6 sent, 6 delivered" "$WORK/solver.log" ||
  { cat "$WORK/solver.log"; fail "the allowed run was not delivered"; }
[[ $(frames_in_manifest "$out") == 6 ]] || fail "expected 6 frames in manifest.tsv"
for f in 0 5; do
  [[ $(stat -c %s "$out/dat/DensField0_$f.df3") == $((6 + 24 * 24 * 1)) ]] || fail "DensField0_$f.df3 size"
done
[[ -s "$out/png/Cam0_5.png" ]] || fail "frame 5 was not rendered"

# Each refused client says why at close; none of their messages reached the server.
grep -q "never answered: .*the server refused this rank's key" "$WORK/stranger.log" ||
  { cat "$WORK/stranger.log"; fail "the unknown client was not told its key was refused"; }
grep -q "never answered: .*requires CURVE (serve --key)" "$WORK/plain.log" ||
  { cat "$WORK/plain.log"; fail "the plaintext client was not told the server requires CURVE"; }
grep -q "never answered: .*is server_key that server's public key" "$WORK/wrongkey.log" ||
  { cat "$WORK/wrongkey.log"; fail "the client with the wrong server key was not told"; }
stranger_pub=$(cut -c1-40 "$keys/stranger.pub")
grep -qF "refused a connection from 127.0.0.1 (client key $stranger_pub): its key is not in the allow-list $WORK/clients.allow" "$out.log" ||
  fail "the server did not log the unknown key"
grep -q "refused a connection from .*: \($plain_refused\)" "$out.log" || fail "the server did not log the plaintext client"
grep -q "refused a connection from .*: its CURVE handshake does not decrypt" "$out.log" ||
  fail "the server did not log the client with the wrong server key"
n=$(grep -o "[0-9]* connections refused (CURVE)" "$out.log" | cut -d' ' -f1)
[[ -n "$n" && "$n" -ge 3 ]] || fail "the summary does not count the refused connections"
# Only the allowed run's messages arrived: its 2 ranks' Hellos, Config, 6 frames x (2 payloads + EOF), Byes.
grep -q " 0 rejected" "$out.log" || fail "the server rejected messages (a refused client got through?)"
(( $(grep -c "refused a connection" "$out.log") <= 3 * 4 + 2 )) || fail "refusals are not rate-limited in the log"
echo "PASS"
