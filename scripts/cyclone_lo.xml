<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS for the test peer (scripts/ros2_peer.py): the loopback interface only, no
     multicast, discovery by unicast to 127.0.0.1 (SPEC §7: no test traffic leaves loopback).
     Pass it as CYCLONEDDS_URI=file://<path to this file>. -->
<CycloneDDS>
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
