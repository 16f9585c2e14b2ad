name: aggressive
version: 1
description: The baseline's skills with strategy thresholds that hit more (faster pucks, wider zone), counter-attack more and defend later.
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:   # only what differs from the baseline (the defaults)
  strategy:
    defend_min_speed: 1.2        # defend only fast pucks ...
    defend_min_time: 0.05
    counter_max_speed: 1.2       # ... counter-attack the rest
    counter_width: 0.45
    counter_min_time: 0.25
    hit_max_speed: 0.8
    hit_y_max: 0.40
    fault_time: 8.0
    min_dwell_steps: 6
  skills:
    hit: {hit_speed: 0.9, backoff: 0.15}
checkpoints: []
