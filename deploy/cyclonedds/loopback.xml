<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS on this host only: the loopback interface, no multicast, the one unicast peer
     127.0.0.1. ParticipantIndex auto is required: with 0.10.2's default (none) two processes on
     one host never discover each other over unicast. Used by the tests and installed as the
     default /etc/splatmapd/cyclonedds.xml. Select it with CYCLONEDDS_URI=file://PATH. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="lo" multicast="false"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers><Peer Address="127.0.0.1"/></Peers>
    </Discovery>
    <!-- Heartbeats every 5 ms (default 100 ms): splatmapd waits for the acks of each map chunk
         before the next (so a large map does not overflow a subscriber's receive buffer and
         delay its poses), and the acks come with the heartbeats. -->
    <Internal>
      <HeartbeatInterval min="1ms" minsched="1ms">5ms</HeartbeatInterval>
    </Internal>
  </Domain>
</CycloneDDS>
