<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS 2.9 profiles of couav: every QoS of the data plane is set here, never in code
  (docs/INTERFACES.md). Loaded by couav::transport::Participant from
  $COUAV_DDS_PROFILES, else from the source tree's deploy/dds/profiles.xml, else from the
  installed share/couav/dds/profiles.xml. The participant profile is chosen with
  $COUAV_DDS_PROFILE (default couav_participant).

  Participant profiles
    couav_participant         UDPv4 only, builtin transports off; simple multicast discovery.
                              The default of separate processes (one host or several). Not
                              shared memory: with Fast DDS 2.9, a process killed with SIGKILL and
                              started again takes the dead one's shared-memory port anew, while
                              its peers go on writing into the segment they had mapped, so it
                              never hears them (docs/RELIABILITY.md); over loopback UDP the step
                              costs the same (docs/PERFORMANCE.md).
    couav_participant_shm     shared memory + UDPv4 (Fast DDS's default transports), the former
                              default: for processes that are never killed, never restarted.
    couav_participant_local   shared memory only, builtin transports off: no socket, so nothing
                              off this host can reach it. The embedded default (every service
                              in one process: couav run, couav experiment).
    couav_participant_udp     UDPv4 only, builtin transports off (as couav_participant): the
                              name compose uses for containers, where shared memory silently
                              drops data across container boundaries.
    couav_participant_client  UDPv4 only, Discovery Server CLIENT of the server with GUID prefix
                              44.53.00.5f.45.50.52.4f.53.49.4d.41 (server id 0 of `fastdds
                              discovery`), at 127.0.0.1:11811 unless
                              $COUAV_DDS_DISCOVERY_SERVER=host:port overrides the locator.
                              For multi-host runs where multicast does not cross the network.
    discovery_server          the matching SERVER (same prefix), listening on UDPv4 port 11811
                              on every interface; `fastdds discovery -i 0` is equivalent.

  Data writer / reader profiles (the same name on both sides)
    reliable_keep_all  RELIABLE, KEEP_ALL, VOLATILE: clock, observations, actions, link
                       request/response. Nothing is dropped: a full reader blocks the writer
                       (flow control) instead of losing a sample.
    in_process_keep_all  BEST_EFFORT, KEEP_ALL, VOLATILE: the same topics when every service
                       is in one process (EmbeddedSystem: couav run, couav experiment). Intra-process
                       delivery (library_settings below) hands each sample to the reader's
                       history inside write(); with KEEP_ALL and no resource limits nothing can
                       be dropped there, and RELIABLE's heartbeat + acknack per sample only
                       cost time: half of a lockstep step here (docs/PERFORMANCE.md, "Services").
                       Never across processes: over UDP or shared memory a sample can be lost.
    metrics            RELIABLE, KEEP_ALL, TRANSIENT_LOCAL: the episode and training metrics
                       and run events. A writer keeps its newest 256 samples (256 episodes of
                       a fleet_sim's or a station's metrics), so a collector that joins or
                       comes back late still receives them, and one that is matched and
                       acknowledges loses none (a full history waits for its oldest sample to
                       be acknowledged by every reader, then drops it; with no reader matched
                       it drops it at once). The wait is 200 ms at most: a collector matched
                       but paused must not hold up the run, so the new sample is then dropped
                       and counted (service::UnsentSamples). The heartbeat every 100 ms: a
                       collector that joins a full history acknowledges its oldest sample well
                       within that wait. A reader holds up to 8192 (a collector whose database
                       stalls).
    link_metrics       the same for the link metrics, a sample per step with traffic: a writer
                       keeps its newest 8192 (at least 54 episodes of 150 steps).
    latest_state       RELIABLE, KEEP_LAST 1 per instance, TRANSIENT_LOCAL: participant info,
                       a late joiner sees the current state of every participant.
  Resource limits bound every history (docs/INTERFACES.md, "QoS profiles"): the lockstep
  profiles 1024 samples per instance and 8 instances (a topic's instances are the stations; a
  step holds a few samples; Fast DDS wants max_samples to be their product); a full reliable
  reader blocks its writer, a full best-effort one drops, and Fast DDS counts it. latest_state
  256 participants. The metrics topics have no key (idl/couav.idl), so their one instance holds
  a writer's newest 256 samples (link_metrics 8192), a reader's 8192. allocated_samples is what
  is preallocated, at the type's maximum size (bounded in idl/couav.idl): 8 for the lockstep
  topics, whose largest samples are 128 KiB. Payloads are PREALLOCATED_WITH_REALLOC (what a
  held sample costs is measured in docs/PERFORMANCE.md, "Memory over a long run").
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <!-- Intra-process delivery (the default, stated because in_process_keep_all relies on it). -->
  <library_settings>
    <intraprocess_delivery>FULL</intraprocess_delivery>
  </library_settings>
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>couav_udpv4</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>couav_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="couav_participant" is_default_profile="true">
      <rtps>
        <name>couav</name>
        <userTransports>
          <transport_id>couav_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="couav_participant_shm">
      <rtps>
        <name>couav</name>
      </rtps>
    </participant>

    <participant profile_name="couav_participant_local">
      <rtps>
        <name>couav</name>
        <userTransports>
          <transport_id>couav_shm</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="couav_participant_udp">
      <rtps>
        <name>couav</name>
        <userTransports>
          <transport_id>couav_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="couav_participant_client">
      <rtps>
        <name>couav</name>
        <userTransports>
          <transport_id>couav_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <participant profile_name="discovery_server">
      <rtps>
        <name>couav_discovery_server</name>
        <prefix>44.53.00.5f.45.50.52.4f.53.49.4d.41</prefix>
        <userTransports>
          <transport_id>couav_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>0.0.0.0</address>
                <port>11811</port>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
        </builtin>
      </rtps>
    </participant>

    <!-- reliable_keep_all: the lockstep data plane. -->
    <data_writer profile_name="reliable_keep_all">
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>8</max_instances>
          <max_samples_per_instance>1024</max_samples_per_instance>
          <allocated_samples>8</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time>
            <sec>10</sec>
          </max_blocking_time>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="reliable_keep_all">
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>8</max_instances>
          <max_samples_per_instance>1024</max_samples_per_instance>
          <allocated_samples>8</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- in_process_keep_all: the lockstep data plane inside one process (see above). -->
    <data_writer profile_name="in_process_keep_all">
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>8</max_instances>
          <max_samples_per_instance>1024</max_samples_per_instance>
          <allocated_samples>8</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="in_process_keep_all">
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>8</max_instances>
          <max_samples_per_instance>1024</max_samples_per_instance>
          <allocated_samples>8</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- metrics: durable for late joiners (the collector may start after the simulator). -->
    <data_writer profile_name="metrics">
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>256</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>256</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time>
            <sec>0</sec>
            <nanosec>200000000</nanosec>
          </max_blocking_time>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="metrics">
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>8192</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- link_metrics: the metrics profile with a longer writer history (satellite_link writes a
         sample per step with traffic, not per episode). -->
    <data_writer profile_name="link_metrics">
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>8192</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time>
            <sec>0</sec>
            <nanosec>200000000</nanosec>
          </max_blocking_time>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="link_metrics">
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>8192</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- latest_state: the newest sample of every instance (participant info). -->
    <data_writer profile_name="latest_state">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>256</max_samples>
          <max_instances>256</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="latest_state">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>256</max_samples>
          <max_instances>256</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
