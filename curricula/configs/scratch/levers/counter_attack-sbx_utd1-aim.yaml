# Lever: the planar3 hit's learner on the counter-attack. levers/counter_attack-from_defend.yaml (row 23) with SBX's JAX SAC at
# one update per env step and the aim term shot_aim at 2 (row 26), the combination that took the planar3 hit past
# 0.70 (row 25). From scratch: an SBX learner cannot start from the torch defend (init_from).
#   airhockey train counter_attack --config curricula/configs/scratch/levers/counter_attack-sbx_utd1-aim.yaml --seed 0 --out runs/scratch/CS-s0
skill: counter_attack
robot: iiwa14
algorithm: SBX_SAC
algorithm_kwargs:
  learning_rate: 0.0003
  buffer_size: 500000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto_0.1
  policy_kwargs: {net_arch: [128, 128]}
env: {realism: ideal, observe_weights: false, horizon: 150}
action: {interface: ee_velocity, speed_max: 1.5}
episode: {end_at_hit: true, judge_steps: 150}
reward_weights: {ee_puck_distance: 1.0, counter_hit: 1.0, counter_goal: 1.0, counter_miss: 1.0, counter_conceded: 1.0, shot_aim: 2.0}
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
