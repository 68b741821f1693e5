<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant profile of the project's nodes (scripts/env.sh sets
  FASTRTPS_DEFAULT_PROFILES_FILE to this file unless it is already set).

  A participant that already runs learns of one started after it only at its next periodic
  announcement (Fast DDS 2.14, unicast localhost discovery): by default every 3 s, so a node
  started beside a running graph waited 0 to 3 s to be matched. Measured (scripts/benchmarks/
  startup.py, controller_node started beside a waiting plant and trajectory): 4.16-4.27 s from
  process start to the first answered state with the default, 1.70-2.01 s with 0.5 s here.
  Only the announcement period changes; everything else is Fast DDS's and rmw_fastrtps's default.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="adaptive_control_ros_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>500000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
