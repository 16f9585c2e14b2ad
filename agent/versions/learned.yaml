name: learned
version: 2
description: >-
  Every skill trained, no scripted action in the loop: the machine of learned-defend (the baseline's, with the
  seed's block-then-shoot counter-attack) whose defend, counter-attack, hit and prepare states each play a plain
  actor cloned from that state's script by behaviour cloning and DAgger (docs/training.md, "The version learned").
  The scripted skills still run alongside, only to say when a state is done (done_rule scripted, as the clones were
  trained and evaluated); home is the scripted return to the rest posture. The hit, prepare and counter-attack clones
  miss their scripts by far (the scripts plan a stroke the observation does not show): figures in learned.figures.md.
  All four trained under the agent's ATACOM default (zeta_ee 20).
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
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
  - {path: policies/checkpoints/defend/manifest.json, sha256: 48d3003366fd2a817b4184de2e8d1e841c833451fd145f002781ba4ad380a28f}
  - {path: policies/checkpoints/counter_attack/manifest.json, sha256: 7ba346861b698acfa324aac7117c342b839a982c512145f7a9c5b68770bf346b}
  - {path: policies/checkpoints/hit/manifest.json, sha256: 534d9e63f6d75ff9ed68a23547a3673410b32edc66a64673ca065a3966f3707e}
  - {path: policies/checkpoints/prepare/manifest.json, sha256: ea24c765c52ac995a393fae4641c80ada6f56f3741f54e9f8d2500f196a57585}
