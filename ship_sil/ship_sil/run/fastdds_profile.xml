<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS defaults for SIL runs and tests (ship_sil.run.isolation.isolated_env sets
  FASTRTPS_DEFAULT_PROFILES_FILE to this file unless the user has set it). Everything not
  set here stays at the RMW's defaults.

  Participant, leaseAnnouncement: a participant re-announces itself every 0.25 s instead of
  every 3 s. A participant that missed another's initial burst of announcements otherwise
  learns of it only at that one's next periodic announcement (docs/benchmarks.md). The
  start-up handshake (ship_ros_common.startup) waits for
  that, so it is bring-up time.

  Data writer, heartbeatPeriod: a reliable writer asks its readers to acknowledge every
  50 ms instead of every 3 s. A reader acknowledges only when asked, so waiting for the
  acknowledgement of what was sent (rclpy's wait_for_all_acked: the planner's first window,
  every node's last samples) takes up to one heartbeat period. It costs a few heartbeats per
  writer and second, against thousands of messages (docs/benchmarks.md has the
  measurements).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="ship_sil_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="ship_sil_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>50000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
