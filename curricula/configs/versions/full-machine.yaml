name: full-machine
version: 1
description: >-
  The baseline playing its full machine in every env (only_tactic null): in the counter-attack task it defends,
  prepares and hits instead of playing its counter-attack state alone. The demonstrator of
  counter_attack_dagger.yaml, whose whole-episode clone copies that sequence (docs/training.md).
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  only_tactic: null
checkpoints: []
