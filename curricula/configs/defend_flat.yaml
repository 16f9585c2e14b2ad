# Defend from scratch without a range curriculum (the challenge distribution throughout; reward stages as in
# defend.yaml): the baseline of the curriculum comparison. Sizes chosen by benchmarks/train.py
# (docs/training.md, "Speed"): one torch thread, one env copy.
#   airhockey train defend --config curricula/configs/defend_flat.yaml --seed 0 --out runs/defend-flat-s0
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
  policy_kwargs: {net_arch: [128, 128]}
env: {realism: ideal, observe_weights: false}
reward_scale: 0.001
constraint_weight: 1.0
n_envs: 1
vec_env: dummy
total_steps: 300000
torch_threads: 1
schedule: ../schedules/defend-flat.yaml
curriculum_update_steps: 1000
evaluation: {episodes: 100, seed: 10000, every_steps: 25000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
