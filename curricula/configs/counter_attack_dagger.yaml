# Not shipped: the clone scores 0.115 of 200 evaluation episodes, the script 0.66 (docs/training.md, "Shipped
# skills"). The recipe: started from the shipped defend run's best policy (thesis §5.3.3, Fig. 6.2), then
# behaviour cloning of the scripted agent on whole counter-attack episodes with DAgger rounds. SAC
# from scratch stays far below the script on defend (docs/training.md), so this skill is warm-started too.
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
  # a fixed, small entropy coefficient, as for defend (curricula/configs/defend_dagger.yaml)
  ent_coef: 0.001
  policy_kwargs: {net_arch: [256, 256]}
env: {realism: ideal, observe_weights: false}
observe_command: true
# whole episodes (machine_state null): in the counter-attack task the baseline's machine is in its counter_attack
# state in 1 of 40 episodes (it plays defend, prepare and hit there), so the skill learns the whole episode, as the
# thesis trained it, and is evaluated as an agent of its own (agent.skill_agent)
machine_state: null
reward_scale: 0.001
constraint_weight: 1.0
n_envs: 1
vec_env: dummy
# no SAC steps: SAC from the clone (whole episodes) fell from 0.80 to 0.21-0.29 success within 10-25k steps, with
# and without critic pre-training (docs/training.md, "Warm start"); `--steps N` measures it again
total_steps: 0
torch_threads: 1
# the challenge distribution and the full reward (stage 3: the conceded goal and the constraint term too)
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 150000, reward_stage: 3}]
curriculum_update_steps: 1000
init_from: ../../runs/defend-dagger-s0/best/model.zip
# the baseline's full machine (the counter-attack task plays the counter-attack state alone otherwise)
warm_start: {agent: curricula/configs/versions/full-machine.yaml, episodes: 400, seed: 20000, epochs: 40,
             batch_size: 256, learning_rate: 0.001,
             dagger_iterations: 8, dagger_episodes: 200, dagger_epochs: 15}
evaluation: {episodes: 200, seed: 10000, every_steps: 10000, realism: ideal}
checkpoint: {every_steps: 10000, replay_buffer: true}
