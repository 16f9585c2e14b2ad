name: striker
version: 1
description: The baseline machine with the planned strike (policies.strike) in hit and in the counter-attack's shot.
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  # the planned stroke is a resolved acceleration at up to 2 m/s; the height band's slack rows bend it off its line,
  # the equality row holds the table height without bending it. After a strike the posture lies up to 1.4 rad from
  # q0: pulled back at the joint-velocity bound, it dragged the mallet off the puck (13 goals conceded to baseline in
  # a 45,000-step game); posture_scaling lets the posture yield to the EE motion (0 conceded)
  atacom_config: {height_mode: equality, posture_scaling: true}
  skills:
    # the timing assumes the faster shot; aims nearer the centre; cancels all of the puck's motion across the shot;
    # a shorter run-up at once where the full one is out of reach (a slow puck near our end waited 4 s: a fault);
    # the timed shot chosen every other approach step (success 0.752 against 0.747 of 1,000 ideal episodes)
    hit: {strike: planned, shot_speed: 2.6, aim_offset: 0.02, compensation_scale: 1.0, short_run_up: true,
          timing_interval: 2}
checkpoints: []
