# Lever run (docs/training.md, "Learning from scratch"): hit_planar3-agent_atacom.yaml with the shot alone as reward (puck
# progress and goal; no approach or miss term).
#   airhockey train hit --config curricula/configs/scratch/levers/hit_planar3-shot_only.yaml --seed 0 --out runs/levers/shot_only-s0 --steps 80000
skill: hit
robot: planar3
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
reward_weights: {puck_progress: 1.0, goal: 1.0}
reward_scale: 1.0
n_envs: 1
vec_env: dummy
total_steps: 200000
torch_threads: 1
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 200000, reward_stage: 3}]
evaluation: {episodes: 100, seed: 10000, every_steps: 20000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
