name: residual
version: 1
description: >-
  The baseline's machine with its best trained skill per state: residual SAC (AnchoredSAC, docs/training.md) on
  the scripted hit, defend and prepare; the counter-attack stays scripted (the machine does not enter that state
  on the counter-attack task, so a residual there learns nothing). The residuals stay within noise of the scripts:
  figures in residual.figures.md.
factory: agent.hierarchical:build_agent
interpolation_order: 3
params:
  # the ATACOM config these checkpoints were trained with (the agent's default before zeta_ee 20; a checkpoint
  # is refused under another config)
  atacom_config: {zeta_ee: 4.0}
  # the prepare residual was trained before clear_below: with it, a noisy prepare episode in 1,000 touched the EE
  # bound (3 points; none without it), so these versions clear pressed pucks after clear_time only
  skills: {prepare: {clear_below: 0.0}}
  learned:
    # residuals trained inside the machine (machine_state hit / defend / prepare): done as the script would be
    hit: {checkpoint: policies/checkpoints/hit_residual, done_rule: scripted}
    defend: {checkpoint: policies/checkpoints/defend_residual, done_rule: scripted}
    prepare: {checkpoint: policies/checkpoints/prepare_residual, done_rule: scripted}
checkpoints:
  - {path: policies/checkpoints/hit_residual/manifest.json, sha256: 56c0f1575eb999b96bbb6631091e36f8f0d046b71bb63851e22e275494659908}
  - {path: policies/checkpoints/defend_residual/manifest.json, sha256: a91134560a5e9268f05986ac57afb751d7be6252fbf66663de04caec2e88fbeb}
  - {path: policies/checkpoints/prepare_residual/manifest.json, sha256: 53969328ac7da18b4752d486c8f639ab69fa7ee109404f512c83d03ecf4d52b6}
