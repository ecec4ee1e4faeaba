<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS 2.9 profiles of the modeshaper bus. Every participant and endpoint of the server,
  the plant, the SDK and the CLI is created from one of these profiles by name, so transports,
  discovery and (later) DDS Security are configuration, not code. This file is compiled into
  the binaries as the embedded default; point `dds.profiles` (server) or MODESHAPER_DDS_PROFILES
  (every process) at an edited copy to change it.

  Default: this machine only. UDP on 127.0.0.1 for discovery and data, no multicast leaves
  the host. Fast DDS' shared-memory transport (`modeshaper.shm`, below) is defined but not
  used: with it, a client waiting through a server's kill -9 and restart was left unable to
  reach the new server in 2 of 30 runs of the restart test (0 of 30 without it; the restarted
  server takes over the dead one's shared-memory ports and clients keep writing to the old
  ones, eProsima/Fast-DDS#4728, #4737, not in Debian's 2.9.1), and a buffer it reclaimed under
  load started the throughput collapse described at the request writer below. Over UDP on
  loopback the service benchmark's p50 is the same and its throughput 4 % lower
  (docs/benchmarks.md, "service"). To use shared memory on a host where no server is ever
  killed, list `modeshaper.shm` first in `userTransports` in an edited copy.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>modeshaper.shm</transport_id>
        <type>SHM</type>
        <segment_size>4194304</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>modeshaper.udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- unicast discovery reaches participant ids 0..63 on this host -->
        <maxInitialPeersRange>64</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="modeshaper.participant" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>modeshaper.udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>6</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>5</count>
              <period><nanosec>50000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <!-- Job requests and cancels: every sample must arrive; bounded so a flood cannot
         exhaust memory (admission answers BUSY long before these limits). Two samples per
         instance: the request and the unregister the SDK writes once it is answered. With one,
         KEEP_ALL makes unregister_instance wait until the request is acknowledged (a heartbeat
         period, 10 ms), and inside a reception callback (where the acknowledgement would be
         processed) for max_blocking_time: 1 s per job, the benchmark stall of issue 6.
         Heartbeat every 4 ms (10 ms before): with 10 ms, one SDK client at full load (16 jobs
         in flight, ~11 000 jobs/s on this VM in its fast state) fell, in 5 of 6 runs of 120 s,
         from ~11 000 to exactly 800 jobs/s (16 jobs per 20 ms: each round waiting for one
         repair, heartbeat 10 ms + response delays 5 + 5 ms) for tens of seconds, starting at a
         shared-memory "Buffer is being invalidated" in the client; with 4 ms, 0 of 5 runs
         (docs/benchmarks.md, "service", throughput collapse). The heartbeat is sent only while
         a request is unacknowledged. -->
    <data_writer profile_name="modeshaper.request_writer">
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>1</sec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>200000</max_samples>
          <max_instances>100000</max_instances>
          <max_samples_per_instance>2</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>4000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="modeshaper.request_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>200000</max_samples>
          <max_instances>100000</max_instances>
          <max_samples_per_instance>2</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
    </data_reader>

    <!-- Job status and results: keyed state, the last sample per job survives for late or
         reconnecting readers. -->
    <data_writer profile_name="modeshaper.state_writer">
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>1</sec></max_blocking_time>
        </reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>200000</max_samples>
          <max_instances>200000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>10000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="modeshaper.state_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>200000</max_samples>
          <max_instances>200000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
    </data_reader>

    <!-- Server info: the last sample per server; liveliness tells readers a server died. -->
    <data_writer profile_name="modeshaper.server_info_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>3</sec></lease_duration>
          <announcement_period><sec>1</sec></announcement_period>
        </liveliness>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="modeshaper.server_info_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>3</sec></lease_duration>
        </liveliness>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
    </data_reader>

    <!-- Plant telemetry: a stream, a slow watcher must never hold the plant back. -->
    <data_writer profile_name="modeshaper.plant_state_writer">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
    </data_writer>
    <data_reader profile_name="modeshaper.plant_state_reader">
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos></topic>
    </data_reader>

    <!-- Plant commands: every command must arrive, in order. -->
    <data_writer profile_name="modeshaper.plant_command_writer">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
    </data_writer>
    <data_reader profile_name="modeshaper.plant_command_reader">
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <topic><historyQos><kind>KEEP_ALL</kind></historyQos></topic>
    </data_reader>
  </profiles>
</dds>
