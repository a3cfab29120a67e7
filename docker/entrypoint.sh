#!/bin/sh
# skein's container entrypoint: with SKEIN_NETEM set (skein-netem's options, for example
# "--delay-ms 200 --jitter-ms 20"), first puts that impairment on every UDP packet this
# container receives on eth0 (a netfilter queue in the container's own network namespace:
# the service needs cap_add NET_ADMIN), then runs the command. The impairment lasts as long
# as the container.
set -eu
if [ -n "${SKEIN_NETEM:-}" ]; then
  # shellcheck disable=SC2086
  skein-netem --interface "${SKEIN_NETEM_INTERFACE:-eth0}" $SKEIN_NETEM >/tmp/skein-netem.log 2>&1 &
  netem=$!
  i=0
  until grep -q " on ${SKEIN_NETEM_INTERFACE:-eth0}" /tmp/skein-netem.log 2>/dev/null; do
    if ! kill -0 "$netem" 2>/dev/null || [ $i -ge 100 ]; then
      echo "skein-entrypoint: skein-netem did not start (does the service have cap_add: [NET_ADMIN]?):" >&2
      cat /tmp/skein-netem.log >&2
      exit 3
    fi
    i=$((i + 1))
    sleep 0.1
  done
  echo "skein-entrypoint: $(grep " on " /tmp/skein-netem.log | head -1)" >&2
  # The command runs as a child, so that skein-netem is stopped when it ends.
  "$@" &
  child=$!
  trap 'kill -TERM "$child" 2>/dev/null' TERM INT
  set +e
  wait "$child"
  rc=$?
  if kill -0 "$child" 2>/dev/null; then  # the wait was cut short by a signal passed on
    wait "$child"
    rc=$?
  fi
  kill -TERM "$netem" 2>/dev/null
  exit $rc
fi
exec "$@"
