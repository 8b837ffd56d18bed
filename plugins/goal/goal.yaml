# Goal along an arc (plugin "goal"): moves the MPC's goal along the scene's `goal_arc`
# (the corridor) ahead of the vehicle. Units in names. Override in a schedule's
# `params:` or with --set goal.key=value.

# How far ahead of the vehicle, along the arc, the goal is placed. Longer than the MPC's
# horizon at the fastest speed (1 s x 12 m/s): a goal inside the horizon makes the MPC's
# waypoints stop at it, so it would brake. Shorter keeps the straight line to the goal
# near the arc (the chord of a 15 m lead on a 30 m radius is 0.9 m inside it).
lead_m: 15.0

# Schedule-wide shared_params this task takes:
scene_file: ""        # required: the scene, with a goal_arc
