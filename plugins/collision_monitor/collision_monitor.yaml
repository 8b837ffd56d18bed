# The `collision_monitor` task (plugins/collision_monitor): checks the vehicle body against
# the scene at every plant state and ends the run: `collision` (exit 1) on the first
# contact, `reached` (exit 0) within goal_radius_m of the scene's goal, `timeout` (exit 1)
# after timeout_s. Wire it to the plant's TRUE state (fifo), at the plant's rate (500 Hz).
goal_radius_m: 5.0        # paper VI: a flight succeeds "within 5 m of the goal" without collision
timeout_s: 0.0            # > 0: fixed timeout; 0: derived from the course, see below
# Derived timeout: |goal - start| / speed_mps * timeout_factor + timeout_margin_s
timeout_factor: 3.0
timeout_margin_s: 10.0
# Schedule-wide shared_params this task takes (see DESIGN.md, "The flight wiring"):
scene_file: ""            # required: the scene the vehicle flies in (models/scene load_scene)
vehicle_radius_m: 0.1     # body sphere radius (paper: about 0.1 m)
speed_mps: 7.0            # desired speed, for the derived timeout
