<?xml version="1.0" encoding="UTF-8" ?>
<!-- Loopback-only DDS for every trigrid process on one host: UDPv4 bound to 127.0.0.1 only;
     the built-in transports (which bind every interface) are off. The processes run with
     ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT, so this profile is all of their DDS set-up.
     No shared memory: when 100 robot processes start at once on 2 cores, some shared-memory
     ports came up broken ("open_and_lock_file failed"; Fast DDS issue 6117), and a robot
     whose port is broken never hears the world. LOCALHOST would add rmw_fastrtps's own
     shared-memory and UDPv4 transports (README, Start-up at scale). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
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
        <!-- Every socket DDS reads from may queue 4 MiB of datagrams (the kernel caps this
             at net.core.rmem_max, 4 MiB on the machines trigrid is measured on; 208 KiB is
             its default elsewhere). With the OS default of 208 KiB, 50 robot processes on 2
             cores overflowed receive buffers some 30 times a step (the world's socket about
             once a step while the team steps), each loss waiting for a heartbeat (below):
             48.2-52.6 ms a step over six runs, with 4 MiB 41.8-49.6 and no loss. -->
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="trigrid_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>trigrid_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <!-- Discovery on 127.0.0.1 (ports from the domain and the participant id), starting
             from the peers with participant ids 0 to maxInitialPeersRange - 1. A unicast
             metatraffic locator also means no multicast one: nothing goes to a multicast
             group. User data takes the transport's own locators: UDPv4 on the one interface
             it may use. -->
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
    <!-- A reliable writer learns of a sample the reader missed (a UDP datagram the kernel
         dropped: with 50 robot processes on 2 cores their receive buffers overflow now and
         then) only at its next heartbeat, 3 s by default: at 50 robots a run had one to five
         steps of 1.9-3.0 s, the whole team waiting for one robot's message (a run of 100, more
         than half its steps). -->
    <data_writer profile_name="trigrid_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
