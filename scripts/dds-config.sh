#!/usr/bin/env bash
# Writes a Cyclone DDS configuration for a swarm spread over several hosts (or network
# namespaces, or containers): DDS bound to one named interface, no multicast, unicast
# discovery to the given peers. The default configuration (dds/cyclonedds-loopback.xml)
# stays loopback-only; use this one only on networks you own.
#
# usage: scripts/dds-config.sh --interface IF --peer ADDR [--peer ADDR ...] > host.xml
#        export CYCLONEDDS_URI=file://$PWD/host.xml
# Every host lists every host (itself included) as a peer; ADDR may be a name.
set -euo pipefail
iface="" peers=()
while [ $# -gt 0 ]; do
  case "$1" in
    --interface) iface=$2; shift 2 ;;
    --peer) peers+=("$2"); shift 2 ;;
    -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "dds-config.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -n "$iface" ] || { echo "dds-config.sh: --interface is required" >&2; exit 2; }
[ ${#peers[@]} -gt 0 ] || { echo "dds-config.sh: at least one --peer is required" >&2; exit 2; }
cat <<XML
<?xml version="1.0" encoding="UTF-8"?>
<!-- skein multi-host configuration, written by scripts/dds-config.sh: interface $iface,
     no multicast, unicast discovery to ${peers[*]}. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="$iface"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>120</MaxAutoParticipantIndex>
      <Peers>
$(for p in "${peers[@]}"; do echo "        <Peer address=\"$p\"/>"; done)
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
XML
