name: learned-hit
version: 1
description: >-
  The baseline's machine with trained hit and prepare skills: residual SAC (AnchoredSAC, no teacher) on the
  scripted hit and on the scripted prepare (docs/training.md, "Residual skills"). No teacher-trained skill reached
  a goal yet ("Automatic curriculum"), so these are the best learned hit and prepare; they stay within noise of the
  scripts. Figures in learned-hit.figures.md.
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  learned:
    # residuals trained inside the machine (machine_state hit / prepare): done when the scripted skill would be
    hit: {checkpoint: policies/checkpoints/hit_residual, done_rule: scripted}
    prepare: {checkpoint: policies/checkpoints/prepare_residual, done_rule: scripted}
checkpoints:
  - {path: policies/checkpoints/hit_residual/manifest.json, sha256: 14b1c3697295883a99bf160c27af32dad7c6ff4047084e8e59d8681de1413ca6}
  - {path: policies/checkpoints/prepare_residual/manifest.json, sha256: bc1f4168e1461409531c022928c483a162a7d4c75e02a7360588310de66e8368}
