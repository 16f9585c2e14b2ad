# Lever: the shot's aim. levers/hit_planar3-sbx_utd1.yaml with the dense aim term shot_aim (100 * min(1, alpha/eps)
# on the step after the hit, docs/tasks.md) at weight 0.5: its most (33 after normalising) is half the goal's (67).
# Most misses of the recipe go wide, and the goal alone says nothing about a near miss.
#   airhockey train hit --config curricula/configs/scratch/levers/hit_planar3-sbx_utd1-aim.yaml --seed 0 --out runs/scratch/Y-s0
skill: hit
robot: planar3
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
reward_weights: {ee_puck_distance: 1.0, puck_progress: 1.0, goal: 0.05, shot_aim: 0.5}
atacom: {ee_x_upper: 1.3, zeta_ee: 4.0}
reward_scale: 1.0
n_envs: 1
vec_env: dummy
total_steps: 900000
torch_threads: 1
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 900000, reward_stage: 3}]
evaluation: {episodes: 100, seed: 10000, every_steps: 20000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
