# Lever: the strike's posture (issue 31). levers/hit-aim.yaml (row 28) with the ee_velocity_posture action: the
# planar EE velocity plus a null-space posture target on q2, q4, q6 (q0 + 0.6 rad x p), so that the learner can reach
# the postures from which the mallet may move at 1.2-2.4 m/s toward the goal (docs/experiments/strike-reach.md; the
# posture the planar action holds allows about 1.0 m/s).
#   airhockey train hit --config curricula/configs/scratch/levers/hit-aim-posture.yaml --seed 0 --out runs/scratch/HP-s0
skill: hit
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
action: {interface: ee_velocity_posture, speed_max: 1.5, posture_joints: [1, 3, 5], posture_range: 0.6}
episode: {end_at_hit: true, judge_steps: 150}
reward_weights: {ee_puck_distance: 1.0, puck_progress: 1.0, goal: 0.05, shot_aim: 0.5}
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
