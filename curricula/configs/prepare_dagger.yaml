# The learned prepare of the version `learned` (no script in the loop; docs/training.md, "The version learned"): the
# defend recipe (behaviour cloning and DAgger of the baseline machine's prepare state, half ideal and half noisy
# episodes) applied to prepare, with one DAgger round. Under the agent's ATACOM default (zeta_ee 20) the clone scored
# 0.245 [0.191, 0.309] of 200 evaluation episodes (seed 10,000); the script's 400 demonstrations 0.815.
#   airhockey train prepare --config curricula/configs/prepare_dagger.yaml --seed 0 --out runs/prepare-dagger-s0
#   airhockey export runs/prepare-dagger-s0 --out policies/checkpoints/prepare
skill: prepare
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
  # a fixed, small entropy coefficient: the clone's spread is narrow (log-likelihood ~11 per action), and the
  # automatic one (target entropy -7) grew to widen it, which undid the clone
  ent_coef: 0.001
  policy_kwargs: {net_arch: [256, 256]}
env: {realism: ideal, observe_weights: false}
observe_command: true
# the machine's prepare state, cloned and evaluated inside the baseline's machine (as for defend)
machine_state: prepare
reward_scale: 0.001
constraint_weight: 1.0
n_envs: 1
vec_env: dummy
# no SAC steps: SAC from the clone (whole episodes) fell from 0.80 to 0.21-0.29 success within 10-25k steps, with
# and without critic pre-training (docs/training.md, "Warm start"); `--steps N` measures it again
total_steps: 0
torch_threads: 1
# the challenge distribution and the full reward (stage 3: the constraint term too)
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 150000, reward_stage: 3}]
curriculum_update_steps: 1000
warm_start: {agent: baseline, episodes: 400, seed: 20000, epochs: 40, batch_size: 256, learning_rate: 0.001,
             # one DAgger round: under zeta_ee 20 eight rounds took the clone's own success from 0.20 (cloning) and
             # 0.23 (round 1) down to 0.005 (round 8; 0.025 on the evaluation), its action error from 0.076 to 0.193
             dagger_iterations: 1, dagger_episodes: 200, dagger_epochs: 15,
             # half the episodes in each profile: a clone of ideal episodes alone stopped 0.778 of noisy ones with 4
             # constraint points, one of noisy episodes alone only 0.678 of ideal ones (docs/training.md)
             realisms: [ideal, noisy]}
evaluation: {episodes: 200, seed: 10000, every_steps: 10000, realism: ideal}
checkpoint: {every_steps: 10000, replay_buffer: true}
