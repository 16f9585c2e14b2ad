# Prepare from scratch (issue 30; docs/training.md, "Learning from scratch"): the planar3 hit's recipe
# (scratch/hit_planar3.yaml) on the prepare task: a planar EE-velocity action up to 1.5 m/s, episodes that end at
# the first hit, judged by playing on with the arm braking (the puck's resting place decides), the approach term
# with the sparse outcome at a weight (0.05) that keeps its 2000 from drowning the approach in the critic, at
# reward_scale 1, 3 s of approach per training episode.
#   airhockey train prepare --config curricula/configs/scratch/prepare.yaml --seed 0 --out runs/scratch/prepare-s0
skill: prepare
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
reward_weights: {ee_puck_distance: 1.0, prepare_outcome: 0.05}
reward_scale: 1.0
n_envs: 1
vec_env: dummy
total_steps: 1500000
torch_threads: 1
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 1500000, reward_stage: 3}]
evaluation: {episodes: 100, seed: 10000, every_steps: 25000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
