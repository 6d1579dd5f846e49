<?xml version="1.0" encoding="UTF-8"?>
<!--
  The project's Fast DDS participant: UDPv4 on the loopback interface only, no shared memory.
  scripts/env.sh points FASTRTPS_DEFAULT_PROFILES_FILE here with
  ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT (rmw_fastrtps then leaves the transports to this
  profile; under LOCALHOST it would add a shared-memory transport of its own).
  Why: a process SIGKILLed while writing to a reader's shared-memory port leaves the port locked,
  and every other writer to that reader then blocks ~1 s (docs/ros_interface.md, "Transport").
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>quad_loopback_udp</transport_id>
        <type>UDPv4</type>
        <!-- As rmw_fastrtps's LOCALHOST range: ports of up to 32 participants per domain. -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <!-- Socket buffers of 4 MB (the kernel caps them at net.core.[rw]mem_max): a lockstep
             graph bursts reliable samples faster than the OS default (208 kB) holds. -->
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="quad_loopback_udp" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>quad_loopback_udp</transport_id>
        </userTransports>
        <!-- Discovery by unicast to 127.0.0.1 (no multicast locator), as LOCALHOST does. -->
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
