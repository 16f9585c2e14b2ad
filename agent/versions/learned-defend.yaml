name: learned-defend
version: 2
description: >-
  The baseline's machine with a learned defend and a learned counter-attack in place of the scripted ones. Defend:
  behaviour cloning and DAgger of the baseline's defend state (a weights-only checkpoint); defend task, 1000
  episodes of seed 0: ideal 0.825 [0.800, 0.847], noisy 0.815 [0.790, 0.838], 0 constraint points. Counter-attack:
  the seed's (block, then shoot at once) as a residual SAC on the scripted block-and-shoot, started from the
  residual defend policy (docs/training.md, "Counter-attack"); it takes approaching pucks up to 3.5 m/s, while in a
  full game the defend state still comes first for pucks faster than 0.5 m/s. Figures: learned-defend.figures.md.
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  # the ATACOM config these checkpoints were trained with (the agent's default before zeta_ee 20; a checkpoint
  # is refused under another config)
  atacom_config: {zeta_ee: 4.0}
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
  - {path: policies/checkpoints/defend/manifest.json, sha256: 36af95283736db86bb248275fbc5c4a67b296795e5fc5352e8fa4846445521e1}
  - {path: policies/checkpoints/counter_attack_residual/manifest.json, sha256: 1c1967a5dff159b987b0b8334a494a2775edf42690dad9d94dd4291fa68585b5}
