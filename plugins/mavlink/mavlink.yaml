# The `mavlink` link task (plugins/mavlink, docs/vehicle.md): Kestrel as a MAVLink 2
# onboard controller of a PX4 (or any MAVLink) autopilot. Compiled into the plugin; a
# schedule's `params:` and `--set mavlink.key=value` overlay them. Units are in the names.

# ---- transport -----------------------------------------------------------------------
transport: udp                 # udp | serial | loopback (an autopilot inside the link, stepped on the
                               # executive's clock: runs without a vehicle, --clock sim, kestrel budget)
udp_bind_address: 0.0.0.0      # where we listen (tests: 127.0.0.1)
udp_port: 14540                # PX4's offboard / onboard-API port (PX4 sends from 14580 to it)
remote_address: ""             # the autopilot's address; "" = learned from its HEARTBEAT
remote_port: 0                 # with remote_address; 0 = learned
serial_device: /dev/ttyACM0    # transport serial: the TELEM port (MAV_x_CONFIG) or USB
serial_baud: 921600            # 9600 .. 3000000 (PX4 TELEM2 default 921600)
loopback_stream_rate_hz: 100   # transport loopback: its ODOMETRY rate (PX4 stream rate)
io_poll_ms: 1                  # the I/O thread wakes at least this often to send (ms)
io_max_reads_per_wake: 64      # datagrams (serial reads) per wake; past it the thread sleeps
                               # io_poll_ms: a flood cannot hold a core (PX4 sends ~1 per ms)
io_fifo_priority: 0            # SCHED_FIFO priority of the I/O thread (1..98; 0 = normal); when
                               # the process may not, one warning and it runs at normal priority

# ---- identity ------------------------------------------------------------------------
system_id: 1                   # ours; a companion computer shares the autopilot's system id
component_id: 191              # MAV_COMP_ID_ONBOARD_COMPUTER
target_system: 0               # the autopilot's system id; 0 = learned from its HEARTBEAT
target_component: 1            # MAV_COMP_ID_AUTOPILOT1
heartbeat_rate_hz: 1.0         # our HEARTBEAT (MAV_TYPE_ONBOARD_CONTROLLER)

# ---- output --------------------------------------------------------------------------
output_mode: position          # position: SET_POSITION_TARGET_LOCAL_NED (PX4 position controller)
                               # attitude: SET_ATTITUDE_TARGET (attitude + thrust; FCs without one)
horizon_lookahead_steps: 1     # position mode: the plan's state this many MPC steps ahead as the
                               # position/velocity setpoint (the acceleration is the command's)
# attitude mode: the geometric controller (plugins/mavlink/attitude_target.hpp)
hover_thrust: 0.345            # normalized thrust that hovers (PX4 MPC_THR_HOVER; 1 / 2.9)
thrust_to_weight: 2.9          # paper VI-D: 1 / 0.35
tilt_max_rad: 1.047            # 60 deg
gravity_mps2: 9.81             # g, for the attitude-mode thrust
brake_kp_per_s: 2.5            # attitude-mode brake a = -kp v + g e_z (the MPC's brake gain)
# Offboard: never armed, never switched by us unless this is true; then MAV_CMD_DO_SET_MODE
# (PX4 custom main mode OFFBOARD) once the setpoint stream has run request_offboard_after_s.
request_offboard: false
request_offboard_after_s: 1.0

# ---- safety (each ends in a brake setpoint with a counted, logged reason) -------------
state_timeout_ms: 100          # newest vehicle state older than this: brake
link_timeout_ms: 1500          # no HEARTBEAT for this long: link lost, brake (PX4 sends it at 1 Hz)
command_timeout_ms: 100        # the MPC command (the plan) older than this: brake (3 MPC periods)
depth_timeout_ms: 200          # with `depth` connected: newest depth frame older than this: brake
reboot_hold_ms: 1000           # after an autopilot reboot (boot time back / sequence restart): brake this long
boot_time_backstep_ms: 100     # the autopilot's boot time going back by more than this is a reboot
