name: striker
version: 1
description: The baseline machine with the planned strike (policies.strike) in hit and in the counter-attack's shot.
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  # the planned stroke is a resolved acceleration at up to 2 m/s; the height band's slack rows bend it off its line,
  # the equality row holds the table height without bending it
  atacom_config: {height_mode: equality}
  skills:
    # the timing assumes the faster shot; aims nearer the centre; cancels all of the puck's motion across the shot
    hit: {strike: planned, shot_speed: 2.6, aim_offset: 0.03, compensation_scale: 1.0}
checkpoints: []
