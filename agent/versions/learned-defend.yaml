name: learned-defend
version: 1
description: >-
  The baseline's machine with a learned defend skill in place of the scripted one (behaviour cloning and DAgger of
  the baseline's defend state, docs/training.md; a weights-only checkpoint). The counter-attack stays scripted: its
  clone is below the goal. Defend task, 1000 episodes of seed 0: ideal 0.825 [0.800, 0.847], noisy 0.815 [0.790,
  0.838], 0 constraint points.
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  learned:
    # cloned inside the machine (machine_state defend): done when the scripted defend would be
    defend: {checkpoint: policies/checkpoints/defend, done_rule: scripted}
checkpoints:
  - {path: policies/checkpoints/defend/manifest.json, sha256: 36af95283736db86bb248275fbc5c4a67b296795e5fc5352e8fa4846445521e1}
