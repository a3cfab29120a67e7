<?xml version="1.0" encoding="UTF-8"?>
<!-- skein's default Cyclone DDS configuration: loopback only, no multicast, unicast
     discovery to 127.0.0.1, room for 121 participants on one host. Every local run and
     test uses it unless CYCLONEDDS_URI points elsewhere. -->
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
    <Internal>
      <!-- A reliable writer with unacknowledged data heartbeats every 500 ms, and never more
           often than every 100 ms (Cyclone's: 100 ms, 5 ms and 20 ms scheduled). At 96 processes on two cores the discovery's heartbeats and their
           acknowledgements at 100 ms kept both cores busy and discovery never completed
           (200 s); at 500 ms the swarm starts in about 25 s. Lockstep, whose states are
           reliable, is as fast (docs/scale.md, "Discovery of a hundred processes"). -->
      <HeartbeatInterval min="100ms" minsched="100ms" max="8s">500ms</HeartbeatInterval>
    </Internal>
  </Domain>
</CycloneDDS>
