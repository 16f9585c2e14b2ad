# The learned counter-attack of the version `learned` (no script in the loop; docs/training.md, "The version
# learned"): the defend recipe (behaviour cloning and DAgger, half ideal and half noisy episodes) applied to the
# counter-attack state of curricula/configs/versions/counter-script.yaml, the seed's block-then-shoot, which the
# counter-attack task plays with home alone (only_tactic auto).
#   airhockey train counter_attack --config curricula/configs/counter_attack_state_dagger.yaml --seed 0 --out runs/counter-state-dagger-s0
#   airhockey export runs/counter-state-dagger-s0 --out policies/checkpoints/counter_attack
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
# the machine's counter-attack state, cloned and evaluated inside counter-script's machine (as for defend)
machine_state: counter_attack
reward_scale: 0.001
constraint_weight: 1.0
n_envs: 1
vec_env: dummy
# no SAC steps (docs/training.md, "Warm start": SAC undid a clone); `--steps N` measures it
total_steps: 0
torch_threads: 1
# the challenge distribution and the full reward (stage 3: the conceded goal and the constraint term too)
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 150000, reward_stage: 3}]
curriculum_update_steps: 1000
warm_start: {agent: curricula/configs/versions/counter-script.yaml, episodes: 400, seed: 20000, epochs: 40,
             batch_size: 256, learning_rate: 0.001,
             dagger_iterations: 8, dagger_episodes: 200, dagger_epochs: 15,
             realisms: [ideal, noisy]}
evaluation: {episodes: 200, seed: 10000, every_steps: 10000, realism: ideal}
checkpoint: {every_steps: 10000, replay_buffer: true}
