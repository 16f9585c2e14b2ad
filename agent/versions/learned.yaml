name: learned
version: 1
description: >-
  Every skill trained, no scripted action in the loop: the machine of learned-defend (the baseline's, with the
  seed's block-then-shoot counter-attack) whose defend, counter-attack, hit and prepare states each play a plain
  actor cloned from that state's script by behaviour cloning and DAgger (docs/training.md, "The version learned").
  The scripted skills still run alongside, only to say when a state is done (done_rule scripted, as the clones were
  trained and evaluated); home is the scripted return to the rest posture. The hit, prepare and counter-attack clones
  miss their scripts by far (the scripts plan a stroke the observation does not show): figures in learned.figures.md.
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  # the ATACOM config these checkpoints were trained with (the agent's default before zeta_ee 20; a checkpoint
  # is refused under another config)
  atacom_config: {zeta_ee: 4.0}
  # counter-attack as in curricula/configs/versions/counter-script.yaml, the machine its clone learned from
  strategy:
    counter_max_speed: 3.5
    counter_width: 0.45
    counter_min_time: 0.1
  skills:
    counter_attack: {mode: block_and_shoot}
  learned:
    # each cloned inside the machine (machine_state <state>): done when the scripted skill would be
    defend: {checkpoint: policies/checkpoints/defend, done_rule: scripted}
    counter_attack: {checkpoint: policies/checkpoints/counter_attack, done_rule: scripted}
    hit: {checkpoint: policies/checkpoints/hit, done_rule: scripted}
    prepare: {checkpoint: policies/checkpoints/prepare, done_rule: scripted}
checkpoints:
  - {path: policies/checkpoints/defend/manifest.json, sha256: 36af95283736db86bb248275fbc5c4a67b296795e5fc5352e8fa4846445521e1}
  - {path: policies/checkpoints/counter_attack/manifest.json, sha256: fcaf95393eaefd2e0bba4a394a0112ec177224a57c9515c582ed3d523bb0e10a}
  - {path: policies/checkpoints/hit/manifest.json, sha256: 85d774058b05072f54bb203f154b288270894e7c1bfb4e8b96b7dc390678f4d9}
  - {path: policies/checkpoints/prepare/manifest.json, sha256: dac5a9dfe5982ca064074953ab6d39663b7ccfa075f3cc5a050a5821c00fb498}
