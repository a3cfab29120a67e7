# Sourced, not run. The share of this machine that one test suite or benchmark run uses,
# named by one variable, SKEIN_SLOT (0..10), so that several suites (several clones, or a
# suite beside a swarm someone is flying on domain 0) can run at once:
#   DDS domains       10 + 20 SKEIN_SLOT ... + 19   (skein_domain N gives the N-th)
#   network namespaces, veths   skn<slot>-*, sk<slot>*
#   compose project and subnet  skein-it<slot>-<pid>, 10.78.<slot>.0/24
#   three-host testbed subnet   10.79.<slot>.0/24 (scripts/three_hosts.sh)
#   netfilter queues            100 + slot (wire_netem), 120 + slot (the wire sweep),
#                               130 + 3 slot .. + 2 (three hosts)
# Unset, the slot is derived from the process id and moved on to the first one no other run
# holds; the run holds it (a lock file in /tmp) until it exits. Set, it is used as given
# (and held the same way, waiting up to 10 minutes if another run holds it).
skein_claim_slot() {
  local want=${SKEIN_SLOT:-} n i
  if [ -n "$want" ]; then
    [[ "$want" =~ ^([0-9]|10)$ ]] || { echo "SKEIN_SLOT must be 0..10, got '$want'" >&2; return 2; }
    # Already held by this shell (or the suite that started it): a second flock on a new
    # descriptor would wait on our own lock.
    [ "${SKEIN_SLOT_HELD:-}" = "$want" ] && return 0
    exec {SKEIN_SLOT_FD}> "/tmp/skein-slot-$want.lock"
    flock -w 600 "$SKEIN_SLOT_FD" || { echo "slot $want stayed taken for 10 minutes" >&2; return 3; }
    export SKEIN_SLOT=$want SKEIN_SLOT_HELD=$want
    return 0
  fi
  for i in $(seq 0 10); do
    n=$(( ($$ + i) % 11 ))
    exec {SKEIN_SLOT_FD}> "/tmp/skein-slot-$n.lock"
    if flock -n "$SKEIN_SLOT_FD"; then
      export SKEIN_SLOT=$n SKEIN_SLOT_HELD=$n
      return 0
    fi
    exec {SKEIN_SLOT_FD}>&-
  done
  echo "every test slot (0..10) is taken by another run" >&2
  return 3
}
# A run started by a suite that holds its slot (test.sh, via ctest) inherits it as it is.
if [ "${SKEIN_SLOT_HELD:-}" != "${SKEIN_SLOT:-unset}" ]; then skein_claim_slot || exit $?; fi
skein_domain() { echo $((10 + 20 * SKEIN_SLOT + $1)); }
