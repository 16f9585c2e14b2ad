name: baseline
version: 1
description: Hierarchical FSM (home, defend, counter-attack, hit, prepare) over scripted skills through ATACOM.
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  filter:
    position_std: 0.002      # m, measurement noise the filter assumes
    accel_std: 2.0           # m/s^2, white-acceleration process noise
    latency_steps: 0         # observation delay compensated (noisy profile delays 1 step) until it is measured:
    estimate_latency: true   # the delay found by comparing the observed joints with the agent's own commands
    gate_sigma: 4.0          # innovation gate (velocity jump: hit, teleport)
    damping: 0.5             # 1/s puck speed decay
    restitution_normal: 0.76
    restitution_tangent: 0.84
    estimate_damping: true   # fit the puck's decay rate online (the noisy profile scales it by U[0.6, 1.4])
  strategy:
    min_dwell_steps: 10
    fault_time: 11.0
    own_side_margin: 0.05
    defend_line_x: 0.80
    defend_min_speed: 0.5
    defend_width: 0.45
    defend_min_time: 0.08
    max_prediction_time: 2.5
    counter_min_speed: 0.3
    counter_max_speed: 0.5
    counter_width: 0.35
    counter_min_time: 0.35
    hit_max_speed: 0.6
    hit_x_min: 0.74
    hit_x_max: 1.35
    hit_y_max: 0.38
    prepare_max_speed: 0.12   # a rolling puck stays with the hit skill until nearly stopped (hit +2.2 / +2.5 points)
    speed_hysteresis: 0.1
    zone_hysteresis: 0.03
  skills:
    home: {x_home: 0.68, speed: 0.8}
    defend: {line_x: 0.80, catch_time: 0.25, catch_ratio: 0.4, done_speed: 0.15}
    counter_attack: {line_x: 0.85, strike_speed: 1.0, bank: true}
    # timing: direct shots only (banks lose half their speed at the rim: 13 of 76 scored), timed against the
    # opponent tracker, clear of its mallet by 4 cm for puck speeds 1.1 m/s +- 3 %; velocity_compensation: strike
    # along the normal that sends a rolling puck along the shot line; urgent_time: a rolling puck about to leave
    # the strike zone within 0.6 s is struck without waiting; strike_x_max: the stroke may go on to x = 1.42 m
    # (ATACOM's EE x bound is 1.45 m below); a puck coming at the mallet triggers the strike from 0.25 m if within
    # 2 cm of the line; incoming_gain: a puck coming at the mallet leaves faster (shot_speed - 0.45 * its velocity
    # along the shot), so its shot is timed at that speed; compensation_scale: cancel half the puck's motion across
    # the line (full cancelling over-turned rolling pucks: 600 episodes, seed 3000: 0.620 -> 0.710 with both)
    hit: {hit_speed: 0.8, approach_speed: 1.0, backoff: 0.20, align_tolerance: 0.006, bank: false, late_factor: 1.5,
          lateral_gain: 10.0, timing: true, shot_speed: 1.1, aim_offset: 0.05, clearance: 0.04, max_wait: 4.0,
          max_time: 6.0, velocity_compensation: true, speed_spread: 0.03, strike_x_max: 1.42, urgent_time: 0.6,
          closing_distance: 0.25, closing_tolerance: 0.02, incoming_gain: 0.45, compensation_scale: 0.5}
    prepare: {push_ratio: 1.3, settle_speed: 0.15, max_vx: 0.07, zone_margin: 0.04}
  learned: {}
  atacom_config: {ee_x_upper: 1.45}   # the stroke at a puck near the centre line is not braked from x = 1.1 m on
  only_tactic: null         # null = full machine; a state name restricts play to home + it
checkpoints: []
