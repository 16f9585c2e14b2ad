name: counter-script
version: 1
description: >-
  The machine the counter-attack residual trains on (curricula/configs/counter_attack_residual.yaml) and the scripted
  counter-attack that learned-defend's learned one is measured against: the baseline's machine with the seed's
  counter-attack (block the puck with the scripted defend, then shoot it with the scripted hit at once) for every
  approaching puck up to 3.5 m/s that crosses the defence line within |y| <= 0.45 (the defend skill's width). In a
  full game the defend state still comes first for pucks faster than 0.5 m/s (the strategy's transition order).
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  strategy:
    counter_max_speed: 3.5
    counter_width: 0.45
    counter_min_time: 0.1
  skills:
    counter_attack: {mode: block_and_shoot}
checkpoints: []
