# Lever: the planar3 hit's recipe on the iiwa14 hit (issue 30; docs/training.md row 21, the default recipe of
# `airhockey train hit` until the posture hit, scratch/hit.yaml, replaced it): scratch/hit_planar3.yaml's EE-velocity
# action, episodes that end at the hit, judged; approach + puck progress + goal at 0.05, reward_scale 1, on the iiwa14
# with the shipped ATACOM defaults, against the hit task's scripted moving opponent.
# (Its runs were runs/scratch/hit-sS; a new one goes elsewhere: runs/scratch/hit-s0 is the default hit's, the start
# of the default counter-attack, whose posture action this recipe lacks.)
#   airhockey train hit --config curricula/configs/scratch/levers/hit-planar.yaml --seed 0 --out runs/scratch/HPL-s0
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
action: {interface: ee_velocity, speed_max: 1.5}
episode: {end_at_hit: true, judge_steps: 150}
reward_weights: {ee_puck_distance: 1.0, puck_progress: 1.0, goal: 0.05}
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
