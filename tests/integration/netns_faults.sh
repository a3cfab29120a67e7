#!/usr/bin/env bash
# The swarm spread over three "hosts" (network namespaces this test creates, joined by veth
# pairs on a bridge in a fourth namespace), each with its own Cyclone configuration from
# scripts/dds-config.sh. Nothing leaves the namespaces. Faults:
#   - 10 % random loss of every UDP datagram in and out of host 1 (followers 1, 2), all flight
#     long (nftables numgen);
#   - 30 ms delay on host 1 (tc netem), where the kernel has netem (else said and skipped);
#   - host 2 (follower 3) cut off the bridge for 2 s of wall clock (8 s of flight at x4),
#     then reconnected.
# Asserts: loss is seen and survived (followers 1, 2 meet the steady-state criterion before
# the cut and stay within 0.25 m of their slots while follower 3 catches up); the
# monitor reports follower 3 silent within 1 s and back after the cut; follower 3
# extrapolates then hovers during the cut and tracks again after it; every row is recorded.
# Needs root and `ip netns`; exits 77 (skipped) without them.
source "$(dirname "$0")/lib.sh"
# Names from this run's slot (scripts/slot.sh): another suite's namespaces are never touched.
P=skn$SKEIN_SLOT
new_netns $P-br $P-h0 $P-h1 $P-h2
ip -n $P-br link add sk${SKEIN_SLOT}br type bridge
ip -n $P-br link set sk${SKEIN_SLOT}br up
peers=()
for h in 0 1 2; do
  ip link add sk${SKEIN_SLOT}v$h netns $P-h$h type veth peer name sk${SKEIN_SLOT}b$h netns $P-br
  ip -n $P-h$h addr add 10.77.0.$((h + 1))/24 dev sk${SKEIN_SLOT}v$h
  ip -n $P-h$h link set sk${SKEIN_SLOT}v$h up
  ip -n $P-br link set sk${SKEIN_SLOT}b$h master sk${SKEIN_SLOT}br up
  peers+=(--peer 10.77.0.$((h + 1)))
done
for h in 0 1 2; do "$SRC/scripts/dds-config.sh" --interface sk${SKEIN_SLOT}v$h "${peers[@]}" > "$WORK/h$h.xml"; done
ip netns exec $P-h0 ping -c1 -W1 10.77.0.3 >/dev/null 2>&1 || ip netns exec $P-h0 bash -c 'exec 3<>/dev/tcp/10.77.0.3/9' 2>/dev/null || true

# Loss on host 1, both directions.
ip netns exec $P-h1 nft -f - <<'NFT'
table inet skein_loss {
  chain out { type filter hook output priority 0; meta l4proto udp numgen random mod 100 < 10 drop; }
  chain in  { type filter hook input priority 0; meta l4proto udp numgen random mod 100 < 10 drop; }
}
NFT
if ip netns exec $P-h1 tc qdisc add dev sk${SKEIN_SLOT}v1 root netem delay 30ms 2>/dev/null; then
  echo "latency: 30 ms netem delay on host 1"
else
  echo "latency: SKIPPED, this kernel has no sch_netem (tc netem); loss and partition still run"
fi

s="$SRC/scenarios/square_straight.yaml"
common=(--scenario "$s" --mode realtime --domain "$(skein_domain 13)")
on() { local h=$1; shift; ip netns exec $P-h$h env CYCLONEDDS_URI="file://$WORK/h$h.xml" "$@"; }
on 0 "$BIN/skein-monitor" "${common[@]}" --out "$WORK/out" -q > "$WORK/monitor.log" 2>&1 &
PIDS+=($!); monitor=$!
on 0 "$BIN/skein-agent" "${common[@]}" --id 0 --speed 4 --wait-monitors 1 -q > "$WORK/a0.log" 2>&1 & PIDS+=($!)
on 1 "$BIN/skein-agent" "${common[@]}" --id 1 -q > "$WORK/a1.log" 2>&1 & PIDS+=($!)
on 1 "$BIN/skein-agent" "${common[@]}" --id 2 -q > "$WORK/a2.log" 2>&1 & PIDS+=($!)
on 2 "$BIN/skein-agent" "${common[@]}" --id 3 -q > "$WORK/a3.log" 2>&1 & PIDS+=($!)

# Cut host 2 off at 20 s of flight, for 2 s of wall clock.
for _ in $(seq 300); do
  [ -f "$WORK/out/link.csv" ] && [ "$(wc -l < "$WORK/out/link.csv")" -gt 1000 ] && break
  sleep 0.1
done
[ -f "$WORK/out/link.csv" ] || fail "the swarm did not start: $(tail -n 3 "$WORK"/*.log)"
ip -n $P-br link set sk${SKEIN_SLOT}b2 down
sleep 2
ip -n $P-br link set sk${SKEIN_SLOT}b2 up
set +e; wait_for $monitor 150; rc=$?; set -e
[ $rc -le 1 ] || fail "monitor exited $rc: $(tail -n 5 "$WORK/monitor.log")"

grep -q "vehicle 3 silent" "$WORK/monitor.log" || fail "follower 3 never reported silent"
grep -q "vehicle 3 is back" "$WORK/monitor.log" || fail "follower 3 never reported back"
python3 - "$WORK/out" <<'PY' || fail "fault checks failed"
import csv, json, sys
d = sys.argv[1]
s = json.load(open(d + "/summary.json"))
rows = list(csv.DictReader(open(d + "/timeseries.csv")))
assert len(rows) == s["steps"], (len(rows), s["steps"])
lost = s["link"]["topics"][0]["lost"]
assert lost > 0, "no state sample lost despite 10 % loss"
silent = [x for x in s["link"]["silent"] if x["id"] == 3]
assert silent and silent[0]["detected_after_s"] <= 1.0, silent
limit = next(c["limit"] for c in s["criteria"] if c["name"] == "steady_rms_formation_error_m")
cut_t = float(next(r["t_s"] for r in rows if not r["v3_x_m"]))
for f in (1, 2):  # under loss: the steady criterion before the cut; bounded by the clipped consensus after
    e = [float(r[f"f{f}_err_m"]) for r in rows if r["steady"] == "1" and float(r["t_s"]) < cut_t]
    rms = (sum(x * x for x in e) / len(e)) ** 0.5
    assert len(e) > 100 and rms <= limit, ("follower under loss", f, rms)
    worst = max(float(r[f"f{f}_err_m"]) for r in rows[10:])
    assert worst < 0.25, ("follower dragged by the straggler", f, worst)
modes3 = [r["v3_mode"] for r in rows if r["v3_mode"]]
assert modes3[-1] == "tracking", modes3[-1]
log3 = open(d + "/../a3.log").read()   # what follower 3 did while nobody could hear it
assert "mode tracking -> extrapolating" in log3 and "mode extrapolating -> hover" in log3, log3
assert "-> tracking" in log3, log3
tail = [float(r["f3_err_m"]) for r in rows[-250:] if r["f3_err_m"]]
assert tail and max(tail) < 0.05, ("follower 3 did not rejoin", max(tail) if tail else None)
print(f"states lost to the network: {lost}; follower 3 silent after {silent[0]['detected_after_s']:.2f} s, "
      f"rejoined (last 5 s error <= {max(tail):.3f} m); followers 1, 2 steady rms <= {limit} m under loss")
PY
pass "three-host swarm rode out loss and a 2 s partition"
