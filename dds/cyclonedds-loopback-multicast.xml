<?xml version="1.0" encoding="UTF-8"?>
<!-- skein's loopback configuration for one-to-many delivery (skein run --multicast): loopback
     only, discovery and data by multicast on it, so that a sample every vehicle reads is
     sent once, as on a radio LAN, and a passive reader (the monitor) costs its writer
     nothing. Linux's loopback carries multicast but does not say so until
     `ip link set lo multicast on`; skein refuses multicast on an interface without the flag,
     and the tests set it only on the loopback of a network namespace of their own.
     One-to-many delivery is a shared medium's, so the reliability protocol is paced for a
     narrow one (docs/network.md, "Start-up on a narrow channel"): heartbeats every second
     (at most every 200 ms), negative acknowledgements after 500 ms, repeated ones after
     3 s, retransmissions to several readers merged into one multicast, and a participant's
     answer to a newcomer's announcement spread over 500 ms. Measured on square_turns_radio
     at 250 kbit/s, this took the start from never (or 35-59 s) to 10-15 s. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="default"/>
      </Interfaces>
      <AllowMulticast>true</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>120</MaxAutoParticipantIndex>
    </Discovery>
    <Internal>
      <HeartbeatInterval min="200ms" minsched="200ms" max="8s">1s</HeartbeatInterval>
      <NackDelay>500ms</NackDelay>
      <AutoReschedNackDelay>3s</AutoReschedNackDelay>
      <RetransmitMerging>adaptive</RetransmitMerging>
      <SPDPResponseMaxDelay>500ms</SPDPResponseMaxDelay>
    </Internal>
  </Domain>
</CycloneDDS>
