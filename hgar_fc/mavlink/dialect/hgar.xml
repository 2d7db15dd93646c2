<?xml version="1.0"?>
<!--
  HGAR dialect (docs/mavlink.md 5 and 8).

  Includes development.xml (which includes common.xml, standard.xml and minimal.xml) as shipped in
  pymavlink 2.4.50's dialects/v20 directory; tools/gen_dialect.py resolves the include there.

  Part 1: standard messages that pymavlink 2.4.50 lacks but the wire contract uses, copied field for
  field from mavlink/mavlink message_definitions/v1.0 (ESC_INFO, ESC_STATUS from common.xml,
  PROTOCOL_VERSION from minimal.xml) with their upstream ids, so that their CRC extras equal what
  QGC and MAVSDK compile in. Their enums ESC_CONNECTION_TYPE and ESC_FAILURE_FLAGS are copied too.
  tests/unit/test_mavlink_dialect.py checks each CRC extra against the upstream value.

  Part 2: the HGAR-specific enums, commands and messages. Ids are chosen to clash with nothing in
  pymavlink's all.xml (also checked by the test): MAV_CMD 31050-31051 (just above the MAV_CMD user
  range 31000-31014), message 44700.
-->
<mavlink>
  <include>development.xml</include>
  <version>3</version>
  <dialect>0</dialect>
  <enums>
    <!-- ================================================ upstream enums missing in pymavlink 2.4.50 -->
    <enum name="MAV_RESULT">
      <description>Result from MAVLink command (upstream common.xml; pymavlink 2.4.50 stops at IN_PROGRESS).</description>
      <entry value="6" name="MAV_RESULT_CANCELLED">
        <description>Command has been cancelled (as a result of receiving a COMMAND_CANCEL message).</description>
      </entry>
    </enum>
    <enum name="ESC_CONNECTION_TYPE">
      <description>Indicates the ESC connection type.</description>
      <entry value="0" name="ESC_CONNECTION_TYPE_PPM">
        <description>Traditional PPM ESC.</description>
      </entry>
      <entry value="1" name="ESC_CONNECTION_TYPE_SERIAL">
        <description>Serial Bus connected ESC.</description>
      </entry>
      <entry value="2" name="ESC_CONNECTION_TYPE_ONESHOT">
        <description>One Shot PPM ESC.</description>
      </entry>
      <entry value="3" name="ESC_CONNECTION_TYPE_I2C">
        <description>I2C ESC.</description>
      </entry>
      <entry value="4" name="ESC_CONNECTION_TYPE_CAN">
        <description>CAN-Bus ESC.</description>
      </entry>
      <entry value="5" name="ESC_CONNECTION_TYPE_DSHOT">
        <description>DShot ESC.</description>
      </entry>
    </enum>
    <enum name="ESC_FAILURE_FLAGS" bitmask="true">
      <description>Flags to report ESC failures.</description>
      <entry value="0" name="ESC_FAILURE_NONE">
        <description>No ESC failure.</description>
      </entry>
      <entry value="1" name="ESC_FAILURE_OVER_CURRENT">
        <description>Over current failure.</description>
      </entry>
      <entry value="2" name="ESC_FAILURE_OVER_VOLTAGE">
        <description>Over voltage failure.</description>
      </entry>
      <entry value="4" name="ESC_FAILURE_OVER_TEMPERATURE">
        <description>Over temperature failure.</description>
      </entry>
      <entry value="8" name="ESC_FAILURE_OVER_RPM">
        <description>Over RPM failure.</description>
      </entry>
      <entry value="16" name="ESC_FAILURE_INCONSISTENT_CMD">
        <description>Inconsistent command failure i.e. out of bounds.</description>
      </entry>
      <entry value="32" name="ESC_FAILURE_MOTOR_STUCK">
        <description>Motor stuck failure.</description>
      </entry>
      <entry value="64" name="ESC_FAILURE_GENERIC">
        <description>Generic ESC failure.</description>
      </entry>
    </enum>
    <!-- ================================================================= HGAR enums -->
    <enum name="HGAR_CONFIGURATION">
      <description>Ground/air configuration of the hybrid ground aerial robot (arm fold state).</description>
      <entry value="1" name="HGAR_CONFIGURATION_GROUND">
        <description>Arms folded upright and locked (85 deg): driving on the wheels.</description>
      </entry>
      <entry value="2" name="HGAR_CONFIGURATION_AIR">
        <description>Arms unfolded and locked (0 deg): flight configuration.</description>
      </entry>
      <entry value="3" name="HGAR_CONFIGURATION_TRANSFORMING_TO_GROUND">
        <description>Folding from AIR to GROUND is in progress.</description>
      </entry>
      <entry value="4" name="HGAR_CONFIGURATION_TRANSFORMING_TO_AIR">
        <description>Unfolding from GROUND to AIR is in progress.</description>
      </entry>
    </enum>
    <enum name="HGAR_PAYLOAD_SOURCE">
      <description>Where the payload mass the controllers use comes from.</description>
      <entry value="0" name="HGAR_PAYLOAD_SOURCE_COMMANDED">
        <description>Set by MAV_CMD_HGAR_SET_PAYLOAD (or the mission item of that command).</description>
      </entry>
      <entry value="1" name="HGAR_PAYLOAD_SOURCE_GRIPPER">
        <description>Measured by the gripper force sensor when the gripper closed.</description>
      </entry>
      <entry value="2" name="HGAR_PAYLOAD_SOURCE_ESTIMATED">
        <description>Estimated in flight from the hover thrust.</description>
      </entry>
    </enum>
    <enum name="HGAR_TRANSFORM_PHASE">
      <description>Phase of the fold/unfold sequence (docs/model.md 6.4).</description>
      <entry value="0" name="HGAR_TRANSFORM_PHASE_IDLE">
        <description>No transformation running.</description>
      </entry>
      <entry value="1" name="HGAR_TRANSFORM_PHASE_SPIN_UP">
        <description>The moving arms' rotors spin up to the hold thrust.</description>
      </entry>
      <entry value="2" name="HGAR_TRANSFORM_PHASE_UNLOCK">
        <description>The arm lock solenoids release.</description>
      </entry>
      <entry value="3" name="HGAR_TRANSFORM_PHASE_MOVE">
        <description>The arms follow the quintic angle reference.</description>
      </entry>
      <entry value="4" name="HGAR_TRANSFORM_PHASE_SEAT">
        <description>Waiting for the arms to settle at the target angle.</description>
      </entry>
      <entry value="5" name="HGAR_TRANSFORM_PHASE_LOCK">
        <description>The arm lock solenoids engage and confirm.</description>
      </entry>
      <entry value="6" name="HGAR_TRANSFORM_PHASE_STOP">
        <description>The moving arms' rotors stop.</description>
      </entry>
      <entry value="7" name="HGAR_TRANSFORM_PHASE_PARK">
        <description>The blades of folded arms are parked vertical.</description>
      </entry>
      <entry value="8" name="HGAR_TRANSFORM_PHASE_UNPARK">
        <description>The blades of folded arms are released from park before spin-up.</description>
      </entry>
      <entry value="9" name="HGAR_TRANSFORM_PHASE_DONE">
        <description>The transformation completed.</description>
      </entry>
      <entry value="10" name="HGAR_TRANSFORM_PHASE_FAULT">
        <description>The transformation failed (stage timeout or lock not confirmed): rotors stopped, arming refused.</description>
      </entry>
    </enum>
    <enum name="HGAR_ARM_LOCK" bitmask="true">
      <description>Arm lock confirmation bits: bit i set means arm i+1 is locked.</description>
      <entry value="1" name="HGAR_ARM_LOCK_ARM1">
        <description>Arm 1 (left) locked.</description>
      </entry>
      <entry value="2" name="HGAR_ARM_LOCK_ARM2">
        <description>Arm 2 (front) locked.</description>
      </entry>
      <entry value="4" name="HGAR_ARM_LOCK_ARM3">
        <description>Arm 3 (right) locked.</description>
      </entry>
      <entry value="8" name="HGAR_ARM_LOCK_ARM4">
        <description>Arm 4 (rear) locked.</description>
      </entry>
    </enum>
    <!-- ================================================================= HGAR commands -->
    <enum name="MAV_CMD">
      <entry value="31050" name="MAV_CMD_HGAR_TRANSFORM" hasLocation="false" isDestination="false">
        <description>Fold the arms for driving (GROUND) or unfold them for flight (AIR). Allowed only when landed, armed and at rest. Long-running: answered IN_PROGRESS with progress, then ACCEPTED or FAILED; COMMAND_CANCEL returns to the start configuration. Also valid as a mission item.</description>
        <param index="1" label="Configuration" enum="HGAR_CONFIGURATION" minValue="1" maxValue="2" increment="1">Target configuration: HGAR_CONFIGURATION_GROUND (1) or HGAR_CONFIGURATION_AIR (2).</param>
        <param index="2" reserved="true" default="0"/>
        <param index="3" reserved="true" default="0"/>
        <param index="4" reserved="true" default="0"/>
        <param index="5" reserved="true" default="0"/>
        <param index="6" reserved="true" default="0"/>
        <param index="7" reserved="true" default="NaN"/>
      </entry>
      <entry value="31051" name="MAV_CMD_HGAR_SET_PAYLOAD" hasLocation="false" isDestination="false">
        <description>Set the payload mass the controllers use; the firmware re-derives mass, CG and inertia at once. Outside the model's fitted range the command is DENIED with the range in a STATUSTEXT. Also valid as a mission item.</description>
        <param index="1" label="Payload" units="kg" minValue="0" maxValue="0.25">Payload mass.</param>
        <param index="2" reserved="true" default="0"/>
        <param index="3" reserved="true" default="0"/>
        <param index="4" reserved="true" default="0"/>
        <param index="5" reserved="true" default="0"/>
        <param index="6" reserved="true" default="0"/>
        <param index="7" reserved="true" default="NaN"/>
      </entry>
    </enum>
  </enums>
  <messages>
    <!-- ================================================ upstream messages missing in pymavlink 2.4.50 -->
    <message id="80" name="COMMAND_CANCEL">
      <description>Cancel a long running command. The target system should respond with a COMMAND_ACK to the original command with result=MAV_RESULT_CANCELLED if the long running process was cancelled. If it has already completed, the cancel action can be ignored. The cancel action can be retried until some sort of acknowledgement to the original command has been received.</description>
      <field type="uint8_t" name="target_system">System executing long running command. Should not be broadcast (0).</field>
      <field type="uint8_t" name="target_component">Component executing long running command.</field>
      <field type="uint16_t" name="command" enum="MAV_CMD">Command ID (of command to cancel).</field>
    </message>
    <message id="290" name="ESC_INFO">
      <description>ESC information for lower rate streaming. Recommended streaming rate 1Hz. See ESC_STATUS for higher-rate ESC data.</description>
      <field type="uint8_t" name="index" instance="true">Index of the first ESC in this message. minValue = 0, maxValue = 60, increment = 4.</field>
      <field type="uint64_t" name="time_usec" units="us">Timestamp (UNIX Epoch time or time since system boot). The receiving end can infer timestamp format (since 1.1.1970 or since system boot) by checking for the magnitude the number.</field>
      <field type="uint16_t" name="counter">Counter of data packets received.</field>
      <field type="uint8_t" name="count">Total number of ESCs in all messages of this type. Message fields with an index higher than this should be ignored because they contain invalid data.</field>
      <field type="uint8_t" name="connection_type" enum="ESC_CONNECTION_TYPE">Connection type protocol for all ESC.</field>
      <field type="uint8_t" name="info" display="bitmask">Information regarding online/offline status of each ESC.</field>
      <field type="uint16_t[4]" name="failure_flags" enum="ESC_FAILURE_FLAGS" display="bitmask">Bitmap of ESC failure flags.</field>
      <field type="uint32_t[4]" name="error_count">Number of reported errors by each ESC since boot.</field>
      <field type="int16_t[4]" name="temperature" units="cdegC" invalid="[INT16_MAX]">Temperature of each ESC. INT16_MAX: if data not supplied by ESC.</field>
    </message>
    <message id="291" name="ESC_STATUS">
      <description>ESC information for higher rate streaming. Recommended streaming rate is ~10 Hz. Information that changes more slowly is sent in ESC_INFO. It should typically only be streamed on high-bandwidth links (i.e. to a companion computer).</description>
      <field type="uint8_t" name="index" instance="true">Index of the first ESC in this message. minValue = 0, maxValue = 60, increment = 4.</field>
      <field type="uint64_t" name="time_usec" units="us">Timestamp (UNIX Epoch time or time since system boot). The receiving end can infer timestamp format (since 1.1.1970 or since system boot) by checking for the magnitude the number.</field>
      <field type="int32_t[4]" name="rpm" units="rpm">Reported motor RPM from each ESC (negative for reverse rotation).</field>
      <field type="float[4]" name="voltage" units="V">Voltage measured from each ESC.</field>
      <field type="float[4]" name="current" units="A">Current measured from each ESC.</field>
    </message>
    <message id="300" name="PROTOCOL_VERSION">
      <description>Version and capability of protocol version. This message can be requested with MAV_CMD_REQUEST_MESSAGE and is used as part of the handshaking to establish which MAVLink version should be used on the network. Every node should respond to a request for PROTOCOL_VERSION to enable the handshaking. Library implementers should consider adding this into the default decoding state machine to allow the protocol core to respond directly.</description>
      <field type="uint16_t" name="version">Currently active MAVLink version number * 100: v1.0 is 100, v2.0 is 200, etc.</field>
      <field type="uint16_t" name="min_version">Minimum MAVLink version supported</field>
      <field type="uint16_t" name="max_version">Maximum MAVLink version supported (set to the same value as version by default)</field>
      <field type="uint8_t[8]" name="spec_version_hash">The first 8 bytes (not characters printed in hex!) of the git hash.</field>
      <field type="uint8_t[8]" name="library_version_hash">The first 8 bytes (not characters printed in hex!) of the git hash.</field>
    </message>
    <message id="395" name="COMPONENT_INFORMATION">
      <deprecated since="2022-04" replaced_by="COMPONENT_METADATA"/>
      <description>Component information message, which may be requested using MAV_CMD_REQUEST_MESSAGE.</description>
      <field type="uint32_t" name="time_boot_ms" units="ms">Timestamp (time since system boot).</field>
      <field type="uint32_t" name="general_metadata_file_crc">CRC32 of the general metadata file (general_metadata_uri).</field>
      <field type="char[100]" name="general_metadata_uri">MAVLink FTP URI for the general metadata file (COMP_METADATA_TYPE_GENERAL), which may be compressed with xz. The string needs to be zero terminated.</field>
      <field type="uint32_t" name="peripherals_metadata_file_crc">CRC32 of peripherals metadata file (peripherals_metadata_uri).</field>
      <field type="char[100]" name="peripherals_metadata_uri">(Optional) MAVLink FTP URI for the peripherals metadata file (COMP_METADATA_TYPE_PERIPHERALS), which may be compressed with xz. The string needs to be zero terminated.</field>
    </message>
    <message id="397" name="COMPONENT_METADATA">
      <description>Component metadata message, which may be requested using MAV_CMD_REQUEST_MESSAGE. This contains the MAVLink FTP URI and CRC for the component's general metadata file.</description>
      <field type="uint32_t" name="time_boot_ms" units="ms">Timestamp (time since system boot).</field>
      <field type="uint32_t" name="file_crc">CRC32 of the general metadata file.</field>
      <field type="char[100]" name="uri">MAVLink FTP URI for the general metadata file (COMP_METADATA_TYPE_GENERAL), which may be compressed with xz. The string needs to be zero terminated.</field>
    </message>
    <!-- ================================================================= HGAR messages -->
    <message id="44700" name="HGAR_STATUS">
      <description>State of the hybrid ground aerial robot that no standard message carries: configuration, transformation, arms, payload and gripper. Streamed at 10 Hz by default. Angles and offsets are in the FRD body frame at the CG.</description>
      <field type="uint32_t" name="time_boot_ms" units="ms">Timestamp (time since system boot).</field>
      <field type="uint8_t" name="configuration" enum="HGAR_CONFIGURATION">Current ground/air configuration.</field>
      <field type="uint8_t" name="transform_phase" enum="HGAR_TRANSFORM_PHASE">Current phase of the fold/unfold sequence.</field>
      <field type="uint8_t" name="transform_progress" units="%" minValue="0" maxValue="100">Progress of the current or last transformation, 0..100.</field>
      <field type="float[4]" name="arm_angle" units="rad">Fold angle of arms 1-4 (0 unfolded for flight, 85 deg folded for driving).</field>
      <field type="float[4]" name="arm_rate" units="rad/s">Fold angular rate of arms 1-4.</field>
      <field type="uint8_t" name="arm_lock" enum="HGAR_ARM_LOCK" display="bitmask">Arm lock confirmation bits (bit i: arm i+1 locked).</field>
      <field type="float[4]" name="rotor_speed" units="rad/s">Rotor speeds 1-4 in the model's rad/s (docs/model.md 3.4: not physical rpm).</field>
      <field type="float" name="payload" units="kg">Payload mass the controllers use.</field>
      <field type="uint8_t" name="payload_source" enum="HGAR_PAYLOAD_SOURCE">Where the payload mass comes from.</field>
      <field type="float[3]" name="cg_offset" units="m">CG offset from the geometric centre in use, FRD (x forward, y right, z down).</field>
      <field type="uint8_t" name="gripper_closed" minValue="0" maxValue="1">Gripper state: 1 closed, 0 open.</field>
    </message>
  </messages>
</mavlink>
