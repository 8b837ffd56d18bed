# The MPC's point-mass model (paper section V-D; values from the public reference
# configuration of avoid-mpc). Units are in the names.
tau_inv_a_per_s: [6.10, 6.22, 15.80]   # inverse time constants of the acceleration response
gain_a: [1.0, 1.0, 1.0]                # K_a, "gains ~1"
tau_inv_yaw_per_s: 6.0                 # yaw response (not in the paper; a first-order lag of ~0.17 s)
gain_yaw: 1.0                          # k_yaw
drag_enabled: false                    # the reference configuration flies without drag
drag_per_s: [0.3, 0.3, 0.0]            # D = diag(dx, dy, dz), body frame, used when drag_enabled
gravity_mps2: 9.81
