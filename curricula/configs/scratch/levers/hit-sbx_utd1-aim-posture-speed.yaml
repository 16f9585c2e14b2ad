# Lever: a strike paid for its speed (issue 31). levers/hit-sbx_utd1-aim-posture.yaml with the seed's speed reward
# at the hit (counter_hit, 100 + 50 |v|^3, Eq. 5.5) at weight 0.1: 19 at 1.2 m/s, 50 at 2.0 and 88 at 2.5 against
# the goal's 100 and the aim's 50 (raw, before normalising). Without it nothing pays a fast shot but the outcome.
#   airhockey train hit --config curricula/configs/scratch/levers/hit-sbx_utd1-aim-posture-speed.yaml --seed 0 --out runs/scratch/HS-s0
skill: hit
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
action: {interface: ee_velocity_posture, speed_max: 1.5, posture_joints: [1, 3, 5], posture_range: 0.6}
episode: {end_at_hit: true, judge_steps: 150}
reward_weights: {ee_puck_distance: 1.0, puck_progress: 1.0, goal: 0.05, shot_aim: 0.5, counter_hit: 0.1}
reward_scale: 1.0
n_envs: 1
vec_env: dummy
total_steps: 2000000
torch_threads: 1
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 2000000, reward_stage: 3}]
evaluation: {episodes: 100, seed: 10000, every_steps: 50000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
