name: learned-defend
version: 2
description: >-
  The baseline's machine with a learned defend and a learned counter-attack in place of the scripted ones. Defend:
  behaviour cloning and DAgger of the baseline's defend state (a weights-only checkpoint); defend task, 1000
  episodes of seed 0: ideal 0.857 [0.834, 0.877], noisy 0.847 [0.823, 0.868], 0 constraint points. Counter-attack:
  the seed's (block, then shoot at once) as a residual SAC on the scripted block-and-shoot, started from the
  residual defend policy (docs/training.md, "Counter-attack"); it takes approaching pucks up to 3.5 m/s, while in a
  full game the defend state still comes first for pucks faster than 0.5 m/s. Both trained under the agent's ATACOM
  default (zeta_ee 20). Figures: learned-defend.figures.md.
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  # counter-attack as in curricula/configs/versions/counter-script.yaml, the machine its residual trained on
  strategy:
    counter_max_speed: 3.5
    counter_width: 0.45
    counter_min_time: 0.1
  skills:
    counter_attack: {mode: block_and_shoot}
  learned:
    # cloned inside the machine (machine_state defend): done when the scripted defend would be
    defend: {checkpoint: policies/checkpoints/defend, done_rule: scripted}
    # a residual trained inside the machine (machine_state counter_attack): done as the script would be
    counter_attack: {checkpoint: policies/checkpoints/counter_attack_residual, done_rule: scripted}
checkpoints:
  - {path: policies/checkpoints/defend/manifest.json, sha256: 48d3003366fd2a817b4184de2e8d1e841c833451fd145f002781ba4ad380a28f}
  - {path: policies/checkpoints/counter_attack_residual/manifest.json, sha256: 051fd624d998cad8fd9824e7e49be020a86299a3bceacbb8c35de192053b2a0b}
