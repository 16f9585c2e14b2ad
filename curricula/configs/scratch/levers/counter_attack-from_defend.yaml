# Lever: the counter-attack from the scratch defend (issue 30; docs/training.md row 23, the default recipe of
# `airhockey train counter_attack` until the start from the hit, scratch/counter_attack.yaml, replaced it; the base
# of curricula/experiments/counter-init.yaml): the seed started its counter-attack from its defend policy; here
# that policy is the defend trained from scratch (scratch/defend.yaml, seed 0, its best model), so no script, clone,
# residual or demonstration is in the loop. The defend recipe's action (planar EE velocity up to 1.5 m/s), entropy
# start and reward scale, with the counter-attack task's reward (approach, Eq. 5.5's hit 100 + 50|v|^3, goal,
# far-rim miss, conceded goal and the constraint term) on episodes that end at the hit, judged by playing on with
# the arm braking (the thesis's episode design for its defend and counter-attack, §5.1-5.2).
#   airhockey train defend --config curricula/configs/scratch/defend.yaml --seed 0 --out runs/scratch/defend-s0
#   airhockey train counter_attack --config curricula/configs/scratch/levers/counter_attack-from_defend.yaml \
#     --seed 0 --out runs/scratch/CD-s0
skill: counter_attack
robot: iiwa14
algorithm: SAC
algorithm_kwargs:
  learning_rate: 0.0003
  buffer_size: 500000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.99
  train_freq: 2
  gradient_steps: 1
  ent_coef: auto_0.1
  policy_kwargs: {net_arch: [128, 128]}
env: {realism: ideal, observe_weights: false, horizon: 150}
action: {interface: ee_velocity, speed_max: 1.5}
episode: {end_at_hit: true, judge_steps: 150}
reward_scale: 0.1
n_envs: 1
vec_env: dummy
total_steps: 1500000
torch_threads: 1
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 1500000, reward_stage: 3}]
evaluation: {episodes: 100, seed: 10000, every_steps: 25000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
init_from: ../../../../runs/scratch/defend-s0/best/model.zip
