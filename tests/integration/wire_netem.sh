#!/usr/bin/env bash
# skein-netem, the netfilter-queue delay line, on real packets in a network namespace this
# test creates (loopback inside it; nothing leaves the namespace):
#   1. 50 ms configured: the probe's median one-way delay within 2 ms of it (p99 printed);
#   2. 20 % loss: the probe's loss rate within 4 binomial standard errors; a shared channel
#      adds a probe's airtime, and one too narrow tail-drops and says so;
#   3. a distributed real-time flight (one process per vehicle, x1) with 100 ms added on the
#      wire to every DDS packet gives formation metrics within a stated tolerance of the
#      same scenario with a 100 ms `network:` delay in skein sim;
#   4. its rules are gone afterwards.
# Needs root and `ip netns`; exits 77 (skipped) without them.
source "$(dirname "$0")/lib.sh"
NS=skn$SKEIN_SLOT-nt
Q=$((100 + SKEIN_SLOT))
new_netns $NS
netem() { timeout 60 "$BIN/skein-netem" --netns $NS --queue $Q "$@"; }

set +e
line=$(netem --delay-ms 50 --probe 300 -q 2> "$WORK/netem.err"); rc=$?
set -e
if [ $rc -ne 0 ]; then
  # A kernel or image without netfilter queues (or iptables) is skipped, with the reason.
  grep -Eq "netfilter queue|NFQUEUE" "$WORK/netem.err" && { echo "SKIP: $(cat "$WORK/netem.err")"; exit 77; }
  fail "skein-netem exited $rc: $(cat "$WORK/netem.err")"
fi
echo "$line"
python3 - "$line" <<'PY' || fail "50 ms: the median is not within 2 ms"
import re, sys
f = dict(re.findall(r"(p50|p99|loss) ([0-9.]+)", sys.argv[1]))
assert abs(float(f["p50"]) - 50.0) <= 2.0, f
assert float(f["loss"]) == 0.0, f
print(f"ok: 50 ms configured: median {f['p50']} ms, p99 {f['p99']} ms")
PY
line=$(netem --loss 0.2 --probe 2000 -q) || fail "skein-netem exited $?"
echo "$line"
python3 - "$line" <<'PY' || fail "20 % loss: outside the binomial tolerance"
import math, re, sys
loss = float(re.search(r"loss ([0-9.]+)", sys.argv[1]).group(1))
se = math.sqrt(0.2 * 0.8 / 2000)
assert abs(loss - 0.2) <= 4 * se, (loss, se)
print(f"ok: 20 % configured: {loss:.3f} lost (4 standard errors: {4 * se:.3f})")
PY

# A shared channel (--rate-kbps): each probe (36 IP bytes) takes its airtime, 0.288 ms at
# 1 Mbit/s; at 10 kbit/s (100 probes a second offer 28.8 kbit/s) the queue overflows and
# the line says that the channel cannot carry the traffic, naming what it offered.
line=$(netem --rate-kbps 1000 --probe 300 -q) || fail "skein-netem exited $?"
echo "$line"
python3 - "$line" <<'PY' || fail "1 Mbit/s: the median is not the airtime"
import re, sys
f = dict(re.findall(r"(p50|loss) ([0-9.]+)", sys.argv[1]))
assert float(f["loss"]) == 0.0, f
assert abs(float(f["p50"]) - 0.288) <= 0.15, f
print(f"ok: 1 Mbit/s channel: median {f['p50']} ms against an airtime of 0.288 ms")
PY
netem --rate-kbps 10 --queue-kb 2 --probe 300 -q > "$WORK/narrow.out" 2> "$WORK/narrow.err" || fail "skein-netem exited $?"
grep -q "the channel cannot carry this traffic: its median second offered 29 kbit/s" "$WORK/narrow.err" \
  || fail "10 kbit/s: no finding about the channel: $(cat "$WORK/narrow.err")"
python3 - "$(cat "$WORK/narrow.out")" <<'PY' || fail "10 kbit/s: what the channel carried"
import re, sys
got = int(re.search(r"received ([0-9]+)", sys.argv[1]).group(1))
# The channel is busy from the first probe on: in the 2.99 s of probes and the 0.5 s the
# probe waits after them it carries 3.49 s x 10 kbit/s / 288 bit = 121 probes; the rest are
# tail-dropped or still queued.
assert abs(got - 121) <= 4, got
print(f"ok: 10 kbit/s channel: {got} of 300 probes through (121 expected), and the line names the cause")
PY

# 3. The same experiment on the wire and in the model: 30 s of the triangle on turns.
sed -e 's/^duration_s: .*/duration_s: 30/' "$SRC/scenarios/triangle_turns.yaml" > "$WORK/wire.yaml"
sed -e 's/^criteria:/network: {delay_ms: 100}\ncriteria:/' "$WORK/wire.yaml" > "$WORK/model.yaml"
"$BIN/skein" sim "$WORK/model.yaml" --out "$WORK/model" -q || true
"$BIN/skein-netem" --netns $NS --queue $Q --delay-ms 100 --duration 55 -q &  # bounded by --duration
netem_pid=$!
sleep 1
set +e
ip netns exec $NS "$BIN/skein" run "$WORK/wire.yaml" --mode realtime --speed 1 --domain "$(skein_domain 19)" \
  --out "$WORK/wire" -q
rc=$?
set -e
kill -TERM $netem_pid 2>/dev/null || true
wait $netem_pid || true
[ $rc -le 1 ] || fail "the flight on the impaired wire exited $rc"
python3 - "$WORK/wire/summary.json" "$WORK/model/summary.json" <<'PY' || fail "wire and model disagree"
import json, sys
w = json.load(open(sys.argv[1]))["metrics"]
m = json.load(open(sys.argv[2]))["metrics"]
for k, tol in [("max_formation_error_m", 0.05), ("min_separation_m", 0.05), ("max_altitude_error_m", 0.02)]:
    a, b = w[k], m[k]
    print(f"  {k}: wire {a:.4f}, model {b:.4f} (tolerance {tol})")
    assert abs(a - b) <= tol, (k, a, b)
print("ok: 100 ms on the wire flies like 100 ms in the model")
PY
left=$(ip netns exec $NS iptables -S | grep -c SKEIN_NETEM || true)
[ "$left" = 0 ] || fail "skein-netem left $left rules behind"
pass "rules removed"
