<?xml version="1.0" encoding="UTF-8" ?>
<!-- Loopback-only DDS for every trigrid process: shared memory between processes and UDPv4
     bound to 127.0.0.1 only; the built-in transports (which bind every interface) are off. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>trigrid_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>trigrid_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- Discovery on localhost probes this many participant ids per domain: one per
             process, so a run can have well over the default 32 robots. 120 is the most: a
             domain owns 250 ports, two per participant id from the tenth, and a larger range
             would reach into the next domain's ports and let two runs discover each other.
             A participant whose id is out of the range is never announced to: at 100 robot
             processes the world, started last, took id 100 while the range was 100. -->
        <maxInitialPeersRange>120</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="trigrid_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>trigrid_shm</transport_id>
          <transport_id>trigrid_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
