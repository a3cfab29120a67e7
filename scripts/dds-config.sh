#!/usr/bin/env bash
# Writes a Cyclone DDS configuration for a swarm spread over several hosts (or network
# namespaces, or containers): DDS bound to one named interface, no multicast, unicast
# discovery to the given peers. With --multicast, discovery and data go by multicast on that
# interface instead (a sample every host reads is sent once, as on a radio LAN; peers are
# then optional), with the reliability protocol paced for a shared medium; --radio paces a
# unicast one the same way, for a narrow link. The default configuration
# (dds/cyclonedds-loopback.xml) stays loopback-only; use this one only on networks you own.
#
# usage: scripts/dds-config.sh --interface IF (--peer ADDR [--peer ADDR ...] | --multicast) [--radio] > host.xml
#        export CYCLONEDDS_URI=file://$PWD/host.xml
# Every host lists every host (itself included) as a peer; ADDR may be a name.
set -euo pipefail
iface="" peers=() multicast=false radio=false
while [ $# -gt 0 ]; do
  case "$1" in
    --interface) iface=$2; shift 2 ;;
    --peer) peers+=("$2"); shift 2 ;;
    --multicast) multicast=true; shift ;;
    --radio) radio=true; shift ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "dds-config.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -n "$iface" ] || { echo "dds-config.sh: --interface is required" >&2; exit 2; }
[ ${#peers[@]} -gt 0 ] || $multicast || { echo "dds-config.sh: at least one --peer (or --multicast) is required" >&2; exit 2; }
if $multicast; then how="discovery and data by multicast" nic="<NetworkInterface name=\"$iface\" multicast=\"true\"/>"
else how="no multicast, unicast discovery to ${peers[*]}" nic="<NetworkInterface name=\"$iface\"/>"; fi
# A narrow shared link: the reliability protocol paced for it (docs/network.md, "Start-up
# on a narrow channel"), always with --multicast, and with --radio for unicast.
radio_xml=""
if $multicast || $radio; then
  radio_xml='    <Internal>
      <HeartbeatInterval min="200ms" minsched="200ms" max="8s">1s</HeartbeatInterval>
      <NackDelay>500ms</NackDelay>
      <AutoReschedNackDelay>3s</AutoReschedNackDelay>
      <RetransmitMerging>adaptive</RetransmitMerging>
      <SPDPResponseMaxDelay>500ms</SPDPResponseMaxDelay>
    </Internal>
'
fi
peer_xml=""
if [ ${#peers[@]} -gt 0 ]; then
  peer_xml="      <Peers>"$'\n'
  for p in "${peers[@]}"; do peer_xml+="        <Peer address=\"$p\"/>"$'\n'; done
  peer_xml+="      </Peers>"$'\n'
fi
cat <<XML
<?xml version="1.0" encoding="UTF-8"?>
<!-- skein multi-host configuration, written by scripts/dds-config.sh: interface $iface,
     $how. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        $nic
      </Interfaces>
      <AllowMulticast>$multicast</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>120</MaxAutoParticipantIndex>
$peer_xml    </Discovery>
$radio_xml  </Domain>
</CycloneDDS>
XML
