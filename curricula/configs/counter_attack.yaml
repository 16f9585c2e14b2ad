# Counter-attack started from a defend run's best policy (thesis §5.3.3: "the latest defend agent was employed as the
# starting point"), with its own reward and schedule. init_from resolves from this file's folder.
#   airhockey train counter_attack --config curricula/configs/counter_attack.yaml --seed 0 --out runs/counter-s0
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
  policy_kwargs: {net_arch: [128, 128]}
env: {realism: ideal, observe_weights: false}
reward_scale: 0.001
constraint_weight: 1.0
n_envs: 1
vec_env: dummy
total_steps: 300000
torch_threads: 1
schedule: ../schedules/counter-attack.yaml
curriculum_update_steps: 1000
evaluation: {episodes: 100, seed: 10000, every_steps: 25000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
init_from: ../../runs/defend-s0/best/model.zip
