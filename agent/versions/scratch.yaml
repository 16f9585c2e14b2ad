name: scratch
version: 1
description: >-
  Every skill trained from scratch (issue 30): the baseline's machine whose defend, counter-attack, hit and prepare
  states each play a plain actor that SAC trained from the task's reward alone, with no script, clone, residual or
  demonstration in the loop (curricula/configs/scratch/; the counter-attack started from a from-scratch skill, as
  the seed's started from its defend). Each asks for a planar EE velocity (the hit and counter-attack also for
  null-space posture targets) that the agent's ATACOM controller makes safe. The hit, prepare
  and counter-attack were trained on episodes that end at the hit: each state is done at its first observed contact
  (done_rule hit); every state holds the arm until its skill is done (hold). Home is the scripted return to the rest
  posture. Figures and the command that trained each checkpoint: scratch.figures.md.
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  # the counter-attack state takes every puck the counter-attack task sends (speeds up to 3.5 m/s, the whole
  # defence line, until it crosses), as the whole-episode skill was trained: the baseline's thresholds
  # (0.3-0.5 m/s) leave most of them to home
  strategy:
    counter_min_speed: 0.0
    counter_max_speed: 3.5
    counter_width: 0.6
    counter_min_time: 0.0
  learned:
    defend: {checkpoint: policies/checkpoints/scratch/defend, done_after: 3.0, hold: true}
    counter_attack: {checkpoint: policies/checkpoints/scratch/counter_attack, done_after: 3.0, done_rule: hit, hold: true}
    hit: {checkpoint: policies/checkpoints/scratch/hit, done_after: 3.0, done_rule: hit, hold: true}
    prepare: {checkpoint: policies/checkpoints/scratch/prepare, done_after: 3.0, done_rule: hit, hold: true}
checkpoints:
  - {path: policies/checkpoints/scratch/defend/manifest.json, sha256: 81e1279342548dcf4224e05804e16edadc7d8c9750f175a0897dc4ad5ff19613}
  - {path: policies/checkpoints/scratch/counter_attack/manifest.json, sha256: 4ff2958b4e2e706156489b42fed9eb0f2505a66d55982e6c53462be0db0b9359}
  - {path: policies/checkpoints/scratch/hit/manifest.json, sha256: 8d8c319bbf8c5d5167db72fb19bd4b1d6c64ce66e3849ae25dde6a0635551769}
  - {path: policies/checkpoints/scratch/prepare/manifest.json, sha256: 30cc32c971481fa07d1ff4b92d9ca41ebcf1d85d041a9b68c5bd9dad2850151c}
