#!/usr/bin/env bash
# The README's examples, run as written from a fresh copy of the tree (its tracked files,
# with this build as build/): every `build/bin/...` and `scripts/...` line of its code
# blocks, the hand-flying block as five background processes, and the Python snippet.
# Two substitutions keep the machine shared: the test's own DDS domain replaces any
# `--domain N` (and is added to `skein run`), and the live view's port is the test's.
# A line shown with `$ ` and an `error:` answer (skein validate bad.yaml) must exit 2; any
# other must run (exit 0, or 1 where a criterion fails on purpose: headon_off collides).
# ./demo.sh and ./test.sh are not run here (the suite is test.sh; demo.sh is skein run).
source "$(dirname "$0")/lib.sh"
D=$(skein_domain 8)
PORT=$((18100 + SKEIN_SLOT))
TREE="$WORK/clone"
mkdir -p "$TREE"
(cd "$SRC" && git ls-files -z --cached --others --exclude-standard | xargs -0 -I{} cp --parents {} "$TREE/")
ln -s "$(dirname "$BIN")" "$TREE/build"
cd "$TREE"
python3 - "$SRC/README.md" > "$WORK/examples.txt" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
blocks = re.findall(r"```(\w*)\n(.*?)```", text, re.S)
for lang, body in blocks:
    if lang == "python":
        print("PY\t" + body.replace("\n", "\\n"))
        continue
    lines = body.splitlines()
    hand = [l for l in lines if l.startswith("build/bin/skein-monitor") or l.startswith("build/bin/skein-agent")]
    if hand:
        print("HAND\t" + "\\n".join(hand))
        continue
    for i, l in enumerate(lines):
        expect_error = l.startswith("$ ") and i + 1 < len(lines) and lines[i + 1].startswith("error:")
        l = l[2:] if l.startswith("$ ") else l
        if l.startswith("build/bin/") or l.startswith("scripts/"):
            print(("ERR\t" if expect_error else "RUN\t") + l)
PY
[ "$(grep -c . "$WORK/examples.txt")" -ge 8 ] || fail "found too few README examples: $(cat "$WORK/examples.txt")"
local_domain() { sed -E "s/--domain [0-9]+/--domain $D/g; s/--http [0-9]+/--http $PORT/g"; }
n=0
while IFS=$'\t' read -r kind cmd; do
  n=$((n + 1))
  case "$kind" in
    RUN|ERR)
      cmd=$(local_domain <<< "$cmd")
      case "$cmd" in *"skein run "*) [[ "$cmd" == *--domain* ]] || cmd="$cmd --domain $D" ;; esac
      set +e
      timeout 300 bash -c "$cmd" > "$WORK/ex$n.out" 2>&1
      rc=$?
      set -e
      if [ "$kind" = ERR ]; then
        [ $rc -eq 2 ] || fail "README example '$cmd' should be refused (2), exited $rc: $(tail -n 3 "$WORK/ex$n.out")"
      else
        [ $rc -le 1 ] || fail "README example '$cmd' exited $rc: $(tail -n 5 "$WORK/ex$n.out")"
      fi
      pass "exit $rc: $cmd"
      ;;
    HAND)
      pids=()
      while read -r line; do
        [ -z "$line" ] && continue
        line=$(local_domain <<< "$line")
        bash -c "exec $line" > "$WORK/hand$n-${#pids[@]}.out" 2>&1 &
        pids+=($!)
        PIDS+=($!)
      done <<< "$(printf '%b' "$cmd")"
      for p in "${pids[@]}"; do wait_for "$p" 200 || fail "a hand-flown process failed: $(tail -n 3 "$WORK"/hand$n-*.out)"; done
      [ -s runs/hand/summary.json ] || fail "the hand-flown swarm wrote no summary"
      pass "the hand-flying block: ${#pids[@]} processes, $(head -n 1 runs/hand/summary.txt)"
      ;;
    PY)
      printf '%b' "$cmd" > "$WORK/example.py"
      python3 "$WORK/example.py" > "$WORK/py.out" 2>&1 || fail "the README's Python example failed: $(tail -n 3 "$WORK/py.out")"
      pass "the Python example: $(cat "$WORK/py.out")"
      ;;
  esac
done < "$WORK/examples.txt"
