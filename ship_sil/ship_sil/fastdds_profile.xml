<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS participant defaults for SIL runs and tests (ship_sil.isolation.isolated_env sets
  FASTRTPS_DEFAULT_PROFILES_FILE to this file unless the user has set it).

  leaseAnnouncement: a participant re-announces itself every 0.25 s instead of every 3 s.
  A participant that missed another's initial burst of announcements otherwise learns of it
  only at that one's next periodic announcement: measured here, 4 processes started 0.4 s
  apart matched their endpoints up to 3.8 s after start with the default and within 2.2 s
  with this profile. The start-up handshake (ship_plant.ros_interface) waits for that, so it
  is bring-up time. Everything else stays at the RMW's defaults.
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
  </profiles>
</dds>
