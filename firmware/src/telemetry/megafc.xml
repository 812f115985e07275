<?xml version="1.0"?>
<!-- megafc.xml - the firmware's MAVLink dialect.

     common.xml (from the pymavlink wheel) plus the compass-calibration progress message and
     commands that only ardupilotmega.xml defines, copied here unchanged so their CRC extras match
     ArduPilot's and any ground station that knows ardupilotmega decodes them. Kept small on
     purpose: including ardupilotmega.xml whole would pull in five vendor dialects.
     gen_mavlink.py generates the C headers from it into build/mavlink/. -->
<mavlink>
  <include>common.xml</include>
  <enums>
    <enum name="MAV_CMD">
      <entry value="42424" name="MAV_CMD_DO_START_MAG_CAL" hasLocation="false" isDestination="false">
        <description>Initiate a magnetometer calibration.</description>
        <param index="1" label="Magnetometers Bitmask" minValue="0" maxValue="255" increment="1">Bitmask of magnetometers to calibrate. Use 0 to calibrate all sensors that can be started (sensors may not start if disabled, unhealthy, etc.). The command will NACK if calibration does not start for a sensor explicitly specified by the bitmask.</param>
        <param index="2" label="Retry on Failure" minValue="0" maxValue="1" increment="1">Automatically retry on failure (0=no retry, 1=retry).</param>
        <param index="3" label="Autosave" minValue="0" maxValue="1" increment="1">Save without user input (0=require input, 1=autosave).</param>
        <param index="4" label="Delay" units="s">Delay.</param>
        <param index="5" label="Autoreboot" minValue="0" maxValue="1" increment="1">Autoreboot (0=user reboot, 1=autoreboot).</param>
        <param index="6">Empty.</param>
        <param index="7">Empty.</param>
      </entry>
      <entry value="42425" name="MAV_CMD_DO_ACCEPT_MAG_CAL" hasLocation="false" isDestination="false">
        <description>Accept a magnetometer calibration.</description>
        <param index="1" label="Magnetometers Bitmask" minValue="0" maxValue="255" increment="1">Bitmask of magnetometers that calibration is accepted (0 means all).</param>
        <param index="2">Empty.</param>
        <param index="3">Empty.</param>
        <param index="4">Empty.</param>
        <param index="5">Empty.</param>
        <param index="6">Empty.</param>
        <param index="7">Empty.</param>
      </entry>
      <entry value="42426" name="MAV_CMD_DO_CANCEL_MAG_CAL" hasLocation="false" isDestination="false">
        <description>Cancel a running magnetometer calibration.</description>
        <param index="1" label="Magnetometers Bitmask" minValue="0" maxValue="255" increment="1">Bitmask of magnetometers to cancel a running calibration (0 means all).</param>
        <param index="2">Empty.</param>
        <param index="3">Empty.</param>
        <param index="4">Empty.</param>
        <param index="5">Empty.</param>
        <param index="6">Empty.</param>
        <param index="7">Empty.</param>
      </entry>
    </enum>
  </enums>
  <messages>
    <message id="191" name="MAG_CAL_PROGRESS">
      <description>Reports progress of compass calibration.</description>
      <field type="uint8_t" name="compass_id" instance="true">Compass being calibrated.</field>
      <field type="uint8_t" name="cal_mask">Bitmask of compasses being calibrated.</field>
      <field type="uint8_t" name="cal_status" enum="MAG_CAL_STATUS">Calibration Status.</field>
      <field type="uint8_t" name="attempt">Attempt number.</field>
      <field type="uint8_t" name="completion_pct" units="%">Completion percentage.</field>
      <field type="uint8_t[10]" name="completion_mask">Bitmask of sphere sections (see http://en.wikipedia.org/wiki/Geodesic_grid).</field>
      <field type="float" name="direction_x">Body frame direction vector for display.</field>
      <field type="float" name="direction_y">Body frame direction vector for display.</field>
      <field type="float" name="direction_z">Body frame direction vector for display.</field>
    </message>
  </messages>
</mavlink>
