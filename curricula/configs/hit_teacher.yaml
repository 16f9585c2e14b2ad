# Hit with the automatic curriculum (issue 14; docs/training.md, "Automatic curriculum (teachers)"): SAC on the
# ATACOM action space, the student observes the reward coefficients a teacher chooses for each episode. The sizes
# are defend.yaml's (benchmarks/train.py: one torch thread, one env copy). The experiment file replaces the teacher's
# name and kwargs:
#   airhockey train hit --config curricula/configs/hit_teacher.yaml --seed 0 --out runs/hit-teacher-s0
#   airhockey experiment curricula/experiments/hit-teachers.yaml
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
  policy_kwargs: {net_arch: [128, 128]}
env: {realism: ideal, observe_weights: true}
reward_scale: 0.001
constraint_weight: 1.0
n_envs: 1
vec_env: dummy
total_steps: 300000
torch_threads: 1
# the challenge distribution throughout; stage 3 keeps the constraint term beside the teacher's coefficients (a
# shipped skill must score 0 constraint points)
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 300000, reward_stage: 3}]
curriculum_update_steps: 1000
teacher:
  name: lp_ucb
  kwargs: {}
  # the hit task's features but the constraint term, the target feature last (the angles' far corner)
  features: [ee_progress, puck_progress, ee_speed, goal]
  # evaluated (and exported) observing the goal alone, as the seed's evaluation environment
  target: {goal: 1.0}
  assign: episode
  smoothing: null
evaluation: {episodes: 100, seed: 10000, every_steps: 25000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
