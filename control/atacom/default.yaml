# Shipped defaults of the ATACOM controller (control/atacom). Every key is validated; see docs/atacom.md.
level: acceleration          # acceleration (state q, dq; control ddq) | velocity (state q; control dq)
acc_scale: 0.9               # a_bar = acc_scale * joint_acc_limit
vel_fraction: 0.9            # controller velocity bound = vel_fraction * 0.95 * v_max
joint_pos_margin: 0.05       # rad inside 0.95 * joint limit
ee_margin: 0.02              # m inside the EE x lower bound and |y| bound
ee_x_upper: 1.3              # m, EE x upper bound (null disables)
link_margin: 0.02            # m above the elbow/wrist minimum height 0.25
height_mode: band            # band (two rows at h +- height_band) | equality (z = h, action_dim - 1)
height_band: 0.005           # m
zeta_joint: 3.0              # 1/s viability gains
zeta_ee: 4.0
zeta_height: 10.0
zeta_link: 4.0
slack_type: exp              # linear | exp | soft_corner
slack_beta: 3.0
slack_vs: 2.0
slack_tol: 1.0e-6
error_gain: 25.0             # lambda, 1/s (lambda * dt <= 1)
drift_compensation: vanilla  # vanilla | enforced
drift_clipping: true
release_receding_rows: true
basis_smoothing: true
safety_kp: 5.0               # 1/s
safety_kv: 20.0              # 1/s
action_smoothing: 1.0        # 1 disables
resync_threshold: 0.1        # rad
ee_velocity_time_constant: 0.04  # s
posture_gain: 2.0            # 1/s
height_gain: 10.0            # 1/s
