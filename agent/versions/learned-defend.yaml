name: learned-defend
version: 1
description: >-
  The baseline's machine with learned skills in place of the scripted defend and counter-attack (SAC actors
  warm-started by behaviour cloning and DAgger from the baseline, docs/training.md; weights-only checkpoints).
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  learned:
    # cloned inside the machine (machine_state defend): done when the scripted defend would be
    defend: {checkpoint: policies/checkpoints/defend, done_rule: scripted}
checkpoints:
  - {path: policies/checkpoints/defend/manifest.json, sha256: 36af95283736db86bb248275fbc5c4a67b296795e5fc5352e8fa4846445521e1}
