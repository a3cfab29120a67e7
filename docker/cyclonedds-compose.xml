<?xml version="1.0" encoding="UTF-8"?>
<!-- skein multi-host configuration, written by scripts/dds-config.sh: interface eth0,
     no multicast, unicast discovery to ${SKEIN_SUBNET:-10.78.0}.10 ${SKEIN_SUBNET:-10.78.0}.11 ${SKEIN_SUBNET:-10.78.0}.12 ${SKEIN_SUBNET:-10.78.0}.13 ${SKEIN_SUBNET:-10.78.0}.14. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="eth0"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>120</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="${SKEIN_SUBNET:-10.78.0}.10"/>
        <Peer address="${SKEIN_SUBNET:-10.78.0}.11"/>
        <Peer address="${SKEIN_SUBNET:-10.78.0}.12"/>
        <Peer address="${SKEIN_SUBNET:-10.78.0}.13"/>
        <Peer address="${SKEIN_SUBNET:-10.78.0}.14"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
