# Lever: two touches. levers/counter_attack-from_defend.yaml (row 23) on whole 5 s episodes (env.horizon 250) instead of episodes
# that end at the first hit: the defend start stops the puck, and the goal (after our hit, any number of touches
# later) still pays, so the policy may stop the puck and then shoot it, as the scripted counter-attack
# (block_and_shoot) and the baseline's machine (defend, then hit: 0.66 on this task) do. One-touch shots off a puck
# arriving at 1-3 m/s with a restitution of 0.37 go wide 70-90 % of the time (rows 23, 26, 27).
#   airhockey train counter_attack --config curricula/configs/scratch/levers/counter_attack-whole_episodes.yaml --seed 0 --out runs/scratch/CW-s0
# It starts from the defend trained by scratch/defend.yaml (seed 0, runs/scratch/defend-s0), as the recipe does.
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
  ent_coef: auto_0.1
  policy_kwargs: {net_arch: [128, 128]}
env: {realism: ideal, observe_weights: false, horizon: 250}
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
evaluation: {episodes: 100, seed: 10000, every_steps: 25000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
init_from: ../../../../runs/scratch/defend-s0/best/model.zip
