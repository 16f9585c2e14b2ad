# The shipped counter-attack skill: started from the shipped defend run's best policy (thesis §5.3.3, Fig. 6.2), then
# behaviour cloning of the scripted agent in the counter-attack task with DAgger rounds, then SAC with the task's own
# reward. SAC from scratch stays far below the script on defend (docs/training.md), so this skill is warm-started too.
#   airhockey train counter_attack --config curricula/configs/counter_attack_dagger.yaml --seed 0 \
#       --out runs/counter-dagger-s0
skill: counter_attack
robot: iiwa14
algorithm: SAC
algorithm_kwargs:
  learning_rate: 0.0001
  buffer_size: 500000
  # the policy acts from the first step (SB3 plays random actions before learning_starts): the replay buffer
  # already holds the demonstrations and the DAgger rounds
  learning_starts: 0
  batch_size: 256
  gamma: 0.99
  train_freq: 2
  gradient_steps: 1
  ent_coef: auto_0.01
  policy_kwargs: {net_arch: [256, 256]}
env: {realism: ideal, observe_weights: false}
observe_command: true
atacom: {ee_x_upper: 1.45}
reward_scale: 0.001
constraint_weight: 1.0
n_envs: 1
vec_env: dummy
total_steps: 150000
torch_threads: 1
# the challenge distribution and the full reward (stage 3: the conceded goal and the constraint term too)
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 150000, reward_stage: 3}]
curriculum_update_steps: 1000
init_from: ../../runs/defend-dagger-s0/best/model.zip
warm_start: {agent: baseline, episodes: 300, seed: 20000, epochs: 40, batch_size: 256, learning_rate: 0.001,
             dagger_iterations: 6, dagger_episodes: 150, dagger_epochs: 15}
evaluation: {episodes: 200, seed: 10000, every_steps: 25000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
