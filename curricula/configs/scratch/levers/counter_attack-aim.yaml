# Lever: the shot's aim. levers/counter_attack-from_defend.yaml with the dense aim term shot_aim (100 * min(1, alpha/eps) on the
# step after the hit, docs/tasks.md) at weight 2 beside the seed's five at 1: 70-90 % of the recipe's shots go wide.
#   airhockey train counter_attack --config curricula/configs/scratch/levers/counter_attack-aim.yaml --seed 0 --out runs/scratch/CA-s0
# It starts from the defend trained by scratch/defend.yaml (seed 0, runs/scratch/defend-s0), as the recipe does.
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
init_from: ../../../../runs/scratch/defend-s0/best/model.zip
