# Counter-attack as a residual on the seed's scripted counter-attack (issue 13; docs/training.md, "Counter-attack"):
# SAC learns a correction a of the counter-attack state of curricula/configs/versions/counter-script.yaml (block the
# puck with the scripted defend, then shoot it with the scripted hit), which plays clip(a_scripted + scale * a, -1, 1)
# through ATACOM. The counter-attack task plays home + counter-attack (only_tactic auto), so the residual acts from
# the first approach of the puck to the end of the shot. The recipe is defend_residual.yaml's, started, as the seed
# started its counter-attack, from the best defend policy: the defend residual's run (change init_from to the
# defend residual run you start from; without init_from the mean layer starts at zero, at the script).
#   airhockey train defend --config curricula/configs/defend_residual.yaml --seed 0 --out runs/defend-residual-s0 --steps 70000
#   airhockey train counter_attack --config curricula/configs/counter_attack_residual.yaml --seed 0 --out runs/counter-residual-s0 --steps 40000
#   airhockey export runs/counter-residual-s0 --model latest --out policies/checkpoints/counter_attack_residual
skill: counter_attack
robot: iiwa14
algorithm: AnchoredSAC
algorithm_kwargs:
  learning_rate: 0.0001
  buffer_size: 500000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.99
  train_freq: 2
  gradient_steps: 1
  ent_coef: 0.001
  actor_delay: 5000
  anchor_weight: 0.05
  policy_kwargs: {net_arch: [128, 128]}
env: {realism: ideal, observe_weights: false}
observe_command: true
machine_state: counter_attack
residual: {agent: curricula/configs/versions/counter-script.yaml, scale: 0.2}
reward_scale: 0.001
constraint_weight: 1.0
n_envs: 1
vec_env: dummy
total_steps: 100000
torch_threads: 1
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 100000, reward_stage: 3}]
curriculum_update_steps: 1000
evaluation: {episodes: 200, seed: 10000, every_steps: 10000, realism: ideal}
checkpoint: {every_steps: 10000, replay_buffer: true}
# the defend residual run (its best model: 60k steps for the shipped one)
init_from: ../../runs/defend-residual-s0/best/model.zip
