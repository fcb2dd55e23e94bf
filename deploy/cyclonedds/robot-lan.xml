<?xml version="1.0" encoding="UTF-8"?>
<!-- Example: Cyclone DDS on a robot's LAN, so ROS 2 machines (rmw_cyclonedds) and other DDS
     tools on that network see splatmapd's topics. A documented starting point, not used by the
     tests. To use it: copy over /etc/splatmapd/cyclonedds.xml (CYCLONEDDS_URI in
     /etc/splatmapd/splatmapd.env points there), set the interface, `systemctl restart splatmapd`.
     Domain: every DDS participant that should talk uses the same domain id (ROS_DOMAIN_ID);
     splatmapd takes it from bus.dds.domain_id, "any" here applies this file to every domain. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <!-- The robot's LAN interface: replace eth0 with its name (`ip -br link`). Naming it keeps
           DDS off Wi-Fi, docker bridges and VPNs. Several may be listed, one element each. -->
      <Interfaces>
        <NetworkInterface name="eth0" multicast="true"/>
      </Interfaces>
      <!-- Multicast for discovery only (SPDP): peers find each other without a list of
           addresses; data goes unicast, so a large map snapshot does not flood the LAN. -->
      <AllowMulticast>spdp</AllowMulticast>
      <!-- Largest UDP datagram sent (just under UDP's 64 KiB); IP fragments it on the wire. -->
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <!-- auto: each participant on a host gets its own port pair, so unicast peers (below)
           reach every process; 32 participants per host at most. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <!-- Networks without multicast (some Wi-Fi, routed subnets): set AllowMulticast to false
           above and list each machine here instead. -->
      <!--
      <Peers>
        <Peer Address="192.0.2.10"/>
        <Peer Address="192.0.2.11"/>
      </Peers>
      -->
    </Discovery>
    <!-- Heartbeats every 5 ms (default 100 ms): splatmapd waits for the acks of each map chunk
         before the next (so a large map does not overflow a subscriber's receive buffer and
         delay its poses), and the acks come with the heartbeats. -->
    <Internal>
      <HeartbeatInterval min="1ms" minsched="1ms">5ms</HeartbeatInterval>
      <!-- Large socket receive buffer for the map snapshot's bursts (the kernel caps it at
           net.core.rmem_max; raise that with sysctl for maps of millions of Gaussians). -->
      <SocketReceiveBufferSize min="default" max="8MB"/>
    </Internal>
  </Domain>
</CycloneDDS>
