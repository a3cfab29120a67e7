<?xml version="1.0" encoding="UTF-8"?>
<!-- skein's loopback configuration for one-to-many delivery (skein run --multicast): loopback
     only, discovery and data by multicast on it, so that a sample every vehicle reads is
     sent once, as on a radio LAN, and a passive reader (the monitor) costs its writer
     nothing. Linux's loopback carries multicast but does not say so until
     `ip link set lo multicast on`; skein refuses multicast on an interface without the flag,
     and the tests set it only on the loopback of a network namespace of their own. -->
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
  </Domain>
</CycloneDDS>
