<?xml version="1.0" encoding="UTF-8"?>
<!-- skein's default Cyclone DDS configuration: loopback only, no multicast, unicast
     discovery to 127.0.0.1, room for at least 64 participants on one host. Every local
     run and test uses it unless CYCLONEDDS_URI points elsewhere. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>120</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
