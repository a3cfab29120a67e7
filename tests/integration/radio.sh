#!/usr/bin/env bash
# The swarm on a narrow shared radio channel, on real packets (docs/network.md, "A channel of
# finite capacity"): scripts/radio_channel.sh flies network/square_turns_radio (cut to 40 s)
# in real time inside a network namespace of this test's, every packet through one
# skein-netem channel of 500 kbit/s (64 kB queue, 20 ms +- 5 ms), with --multicast. Asserts:
#   1. the flight passes its criteria, started within 15 s (measured 3.5 to 6.3 s), with
#      no leader change;
#   2. what it sent: at most 8 kB per vehicle-second in steady flight (measured 6.1 kB),
#      the channel less than 90 % full (measured 0.41); what the vehicles' writers counted
#      (summary.json traffic) within 10 % of what crossed the line (measured 5946 B
#      against 6084: the line also carries discovery and heartbeats), and the bytes of the
#      datagrams the line found user data in within 10 % of the writers' count;
#   3. --multicast is refused, exit 2 with the reason, where lo carries no multicast;
#   4. the network model's twin (network: the same channel, delay and jitter) passes too,
#      and offers the channel what the wire's median second carried, within 15 %
#      (measured 189 against 192 kbit/s);
#   5. network/square_turns_radio_follow, which offers states every step (573 kbit/s), passes
#      at 500 kbit/s with its state send period following the channel, and the periods
#      changed (measured: turn error 0.085 m, mean periods 1.5 to 3 steps).
# Needs root; exits 77 (skipped) without namespaces or netfilter queues.
source "$(dirname "$0")/lib.sh"
[ "$(id -u)" = 0 ] || { echo "SKIP: needs root"; exit 77; }
NS=skn$SKEIN_SLOT-ra
new_netns $NS

# 3. First, the refusal (this namespace's lo has no multicast flag).
set +e
ip netns exec $NS "$BIN/skein" run "$SRC/scenarios/network/square_turns_radio.yaml" --mode realtime --multicast \
  --domain "$(skein_domain 16)" --out "$WORK/refused" -q 2> "$WORK/refused.err"
rc=$?
set -e
[ $rc = 2 ] || fail "--multicast without multicast on lo exited $rc, expected 2"
grep -q "lo does not carry multicast" "$WORK/refused.err" || fail "no reason given: $(cat "$WORK/refused.err")"
[ ! -e "$WORK/refused" ] || fail "a refused run left a folder"
pass "--multicast refused where lo carries none: $(head -c 90 "$WORK/refused.err")..."

set +e
bash "$SRC/scripts/radio_channel.sh" --bin "$BIN" --rates 500 --cast multicast --duration 40 --out "$WORK/radio" \
  > "$WORK/radio.log" 2>&1
rc=$?
set -e
cat "$WORK/radio.log"
if [ $rc -ne 0 ] && grep -Eq "netfilter queue|NFQUEUE" "$WORK/radio/"*.log "$WORK/radio.log" 2>/dev/null; then
  echo "SKIP: no netfilter queues here"; exit 77
fi
[ $rc = 0 ] || fail "radio_channel.sh exited $rc"
python3 - "$WORK/radio/radio.csv" "$WORK/radio/line-500-multicast.json" "$WORK/radio/500-multicast/summary.json" <<'PY' \
  || fail "the flight on a 500 kbit/s channel"
import csv, json, sys
row = next(csv.DictReader(open(sys.argv[1])))
line, summary = json.load(open(sys.argv[2])), json.load(open(sys.argv[3]))
on_line = line["kinds"]["data"]["bytes"]
counted = sum(t["bytes"] for t in summary["traffic"]["topics"].values())
assert abs(on_line - counted) <= 0.1 * on_line, ("user data on the line", on_line, "the writers' count", counted)
assert row["verdict"] == "PASS", row
assert row["start_s"] and float(row["start_s"]) <= 15.0, ("started after", row["start_s"])
per_vs = float(row["offered_bytes_per_vehicle_s"])
assert per_vs <= 8000, ("bytes per vehicle-second", per_vs)
assert float(row["utilisation"]) < 0.9, ("utilisation", row["utilisation"])
sent = float(row["sent_bytes_per_vehicle_s"])
assert abs(sent - per_vs) <= 0.1 * per_vs, ("the writers counted", sent, "the line", per_vs)
assert row["model_verdict"] == "PASS", ("the model's twin", row)
wire, model = float(row["median_second_kbit_per_s"]), float(row["model_offered_kbit_per_s"])
assert abs(model - wire) <= 0.15 * wire, ("the model offers", model, "the wire's median second", wire)
print(f"ok: 500 kbit/s, multicast: PASS, started in {row['start_s']} s, {per_vs:.0f} B per vehicle-second "
      f"({sent:.0f} by the writers' count; user data {on_line} B on the line, {counted} B counted, discovery "
      f"{line['kinds']['discovery']['bytes']} B, control {line['kinds']['control']['bytes']} B), "
      f"channel {float(row['utilisation']):.2f} full, {row['tail_dropped']} tail-dropped, closest {row['closest_m']} m; "
      f"the model: {row['model_verdict']}, {model:.0f} kbit/s offered against the wire's {wire:.0f}, "
      f"turn error {row['model_turn_error_m']} m against {row['turn_error_m']} m")
PY
cell=$WORK/radio/500-multicast
! grep -l "took the lead" "$cell"/logs/agent-*.log >/dev/null 2>&1 || fail "a leader change on the channel"
pass "no leader change"

# 5. More offered than the channel carries: the state send period follows it.
set +e
bash "$SRC/scripts/radio_channel.sh" --bin "$BIN" --scenario "$SRC/scenarios/network/square_turns_radio_follow.yaml" \
  --rates 500 --cast multicast --duration 40 --out "$WORK/follow" > "$WORK/follow.log" 2>&1
rc=$?
set -e
cat "$WORK/follow.log"
[ $rc = 0 ] || fail "radio_channel.sh (following the channel) exited $rc"
python3 - "$WORK/follow/radio.csv" "$WORK/follow/500-multicast/summary.json" <<'PY' || fail "following the channel"
import csv, json, sys
row = next(csv.DictReader(open(sys.argv[1])))
assert row["verdict"] == "PASS", row
periods = [v["state_period"] for v in json.load(open(sys.argv[2]))["traffic"]["vehicles"]]
assert any(p["changes"] > 0 for p in periods), periods
assert all(1 <= p["mean_steps"] <= 8 for p in periods), periods
print(f"ok: states offered every step to 500 kbit/s, following the channel: PASS, turn error {row['turn_error_m']} m, "
      f"channel {float(row['utilisation']):.2f} full, mean periods {[round(p['mean_steps'], 2) for p in periods]}")
PY
