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
  # the ATACOM config these checkpoints were trained with (the agent's default before zeta_ee 20; a checkpoint
  # is refused under another config)
  atacom_config: {zeta_ee: 4.0}
  # the prepare residual was trained before clear_below: with it, a noisy prepare episode in 1,000 touched the EE
  # bound (3 points; none without it), so these versions clear pressed pucks after clear_time only
  skills: {prepare: {clear_below: 0.0}}
  learned:
    # residuals trained inside the machine (machine_state hit / prepare): done when the scripted skill would be
    hit: {checkpoint: policies/checkpoints/hit_residual, done_rule: scripted}
    prepare: {checkpoint: policies/checkpoints/prepare_residual, done_rule: scripted}
checkpoints:
  - {path: policies/checkpoints/hit_residual/manifest.json, sha256: 56c0f1575eb999b96bbb6631091e36f8f0d046b71bb63851e22e275494659908}
  - {path: policies/checkpoints/prepare_residual/manifest.json, sha256: 53969328ac7da18b4752d486c8f639ab69fa7ee109404f512c83d03ecf4d52b6}
