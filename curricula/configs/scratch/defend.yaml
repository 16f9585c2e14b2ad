# Defend from scratch (issue 30; docs/training.md, "Learning from scratch"): the planar3 hit's recipe on the iiwa14
# defend task, no script, clone, residual or demonstration. The learner asks for a planar EE velocity (up to
# 1.5 m/s) that ATACOM makes safe; the defend task's reward (approach, hit, stop, conceded goal and the constraint
# term: reward stage 3 throughout) at a scale where the per-step approach term outweighs SAC's entropy bonus.
#   airhockey train defend --config curricula/configs/scratch/defend.yaml --seed 0 --out runs/scratch/defend-s0
skill: defend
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
env: {realism: ideal, observe_weights: false}
action: {interface: ee_velocity, speed_max: 1.5}
episode: {end_at_hit: false}
reward_scale: 0.1
n_envs: 1
vec_env: dummy
total_steps: 1500000
torch_threads: 1
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 1500000, reward_stage: 3}]
evaluation: {episodes: 100, seed: 10000, every_steps: 50000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
