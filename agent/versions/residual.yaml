name: residual
version: 1
description: >-
  The baseline's machine with its best trained skill per state: residual SAC (AnchoredSAC, docs/training.md) on
  the scripted hit, defend and prepare; the counter-attack stays scripted (the machine does not enter that state
  on the counter-attack task, so a residual there learns nothing). Trained under the agent's ATACOM default (zeta_ee
  20). The residuals stay within noise of the scripts:
  figures in residual.figures.md.
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  learned:
    # residuals trained inside the machine (machine_state hit / defend / prepare): done as the script would be
    hit: {checkpoint: policies/checkpoints/hit_residual, done_rule: scripted}
    defend: {checkpoint: policies/checkpoints/defend_residual, done_rule: scripted}
    prepare: {checkpoint: policies/checkpoints/prepare_residual, done_rule: scripted}
checkpoints:
  - {path: policies/checkpoints/hit_residual/manifest.json, sha256: 14b1c3697295883a99bf160c27af32dad7c6ff4047084e8e59d8681de1413ca6}
  - {path: policies/checkpoints/defend_residual/manifest.json, sha256: c88c04f5333e820f1e6604a503b97113a6a0140f9ab42e5f13618ee4e632ccdc}
  - {path: policies/checkpoints/prepare_residual/manifest.json, sha256: bc1f4168e1461409531c022928c483a162a7d4c75e02a7360588310de66e8368}
