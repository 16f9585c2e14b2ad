# Lever: the fast strike (issue 31). The from-scratch hit of levers/hit-sbx_utd1-aim-posture.yaml (row 33: shots at median
# 1.31 m/s, 0.913 on target) trained on with a faster planar EE-velocity ceiling (speed_max 2.5 m/s against 1.5: the
# best posture lets the mallet reach 1.2-2.4 m/s toward the goal, docs/experiments/strike-reach.md) and the seed's
# speed reward at the hit (counter_hit, 100 + 50 |v|^3, Eq. 5.5, at 0.1: 19 raw at 1.2 m/s, 50 at 2.0, 88 at 2.5).
# ATACOM keeps the constraints at every speed; the actor's action keeps its layout (planar velocity, q2/q4/q6
# posture), so the hit's weights load and act 1.67x faster at the same output.
#   airhockey train hit --config curricula/configs/scratch/levers/hit-fast_strike-from_hit.yaml --seed 0 --out runs/scratch/FS-s0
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
action: {interface: ee_velocity_posture, speed_max: 2.5, posture_joints: [1, 3, 5], posture_range: 0.6}
episode: {end_at_hit: true, judge_steps: 150}
reward_weights: {ee_puck_distance: 1.0, puck_progress: 1.0, goal: 0.05, shot_aim: 0.5, counter_hit: 0.1}
reward_scale: 1.0
n_envs: 1
vec_env: dummy
total_steps: 1000000
torch_threads: 1
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 1000000, reward_stage: 3}]
evaluation: {episodes: 100, seed: 10000, every_steps: 25000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
init_from: ../../../../runs/scratch/HQ-s0/best/model.zip
