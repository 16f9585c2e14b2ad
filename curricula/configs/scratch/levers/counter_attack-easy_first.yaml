# Lever: an initial-state curriculum, easy pucks first. levers/counter_attack-from_defend.yaml (row 23) with the classes of
# schedules/counter-attack.yaml: slower, straighter pucks from further away for 75k steps, then the medium class,
# then the task's own distribution from 200k. Evaluation is on the task's own distribution throughout.
#   airhockey train counter_attack --config curricula/configs/scratch/levers/counter_attack-easy_first.yaml --seed 0 --out runs/scratch/CE-s0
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
env: {realism: ideal, observe_weights: false, horizon: 150}
action: {interface: ee_velocity, speed_max: 1.5}
episode: {end_at_hit: true, judge_steps: 150}
reward_scale: 0.1
n_envs: 1
vec_env: dummy
total_steps: 1500000
torch_threads: 1
schedule:
  # counter-attack.yaml's classes (world frame; hard: the task's own x 0.29-0.65, speed 1-3, angle +-0.5, spin +-10),
  # at the recipe's reward stage 3 throughout, so that only the initial states change
  classes:
    easy: {x: [0.70, 0.90], speed: [1.0, 2.0], angle: [-0.2, 0.2], spin: [-2.0, 2.0]}
    medium: {x: [0.45, 0.90], speed: [1.0, 2.5], angle: [-0.35, 0.35], spin: [-6.0, 6.0]}
    hard: {}
  phases:
    - {hold: easy, steps: 75000, reward_stage: 3}
    - {move: [easy, medium], steps: 25000}
    - {hold: medium, steps: 75000}
    - {move: [medium, hard], steps: 25000}
    - {hold: hard, steps: 1300000}
evaluation: {episodes: 100, seed: 10000, every_steps: 25000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
init_from: ../../../../runs/scratch/defend-s0/best/model.zip
