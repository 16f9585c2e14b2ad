# Prepare as a residual on the scripted prepare (issues 14 / 15; docs/training.md, "Residual skills"): SAC learns a
# correction a of the baseline machine's prepare state, which plays clip(a_scripted + scale * a, -1, 1) through
# ATACOM; the recipe of defend_residual.yaml. The actor's mean layer starts at zero, so the step-0 evaluation is
# the script's own success on those episodes.
#   airhockey train prepare --config curricula/configs/prepare_residual.yaml --seed 0 --out runs/prepare-residual-s0 --steps 40000
#   airhockey export runs/prepare-residual-s0 --out policies/checkpoints/prepare_residual
skill: prepare
robot: iiwa14
algorithm: AnchoredSAC
# defend.yaml's SAC settings (benchmarks/train.py): [128, 128] runs about 2.4x the env steps per second of
# [256, 256] at the same update ratio; the dagger configs' [256, 256] was capacity to reproduce the script's
# actions, which a residual gets for free (the script is added outside the network)
algorithm_kwargs:
  # a slower actor (the first run, at 3e-4 with SB3's automatic entropy and 5,000 uniformly random warm-up
  # steps, fell from the script's 0.85 defend success to 0.53 by 20k steps: docs/training.md)
  learning_rate: 0.0001
  buffer_size: 500000
  # SB3 plays uniformly random residuals (at most scale wide) before learning_starts, filling the replay buffer
  learning_starts: 5000
  batch_size: 256
  gamma: 0.99
  train_freq: 2
  gradient_steps: 1
  # a fixed, small entropy coefficient (as in the dagger configs): the automatic one starts at 1 and widens the
  # spread around the script
  ent_coef: 0.001
  # the actor waits 5,000 updates (10k env steps) for the critics, then stays near the script unless the critic's
  # gain outweighs anchor_weight x |residual|^2 (curricula/anchored_sac.py): plain SAC residuals drifted off the
  # script within 10-20k steps (docs/training.md, "Residual skills")
  actor_delay: 5000
  # 0.05 trained the shipped checkpoint; 1.0 stayed at the script just the same (docs/training.md)
  anchor_weight: 0.05
  policy_kwargs: {net_arch: [128, 128]}
env: {realism: ideal, observe_weights: false}
observe_command: true
# the residual acts in the machine's prepare state only (the machine plays the others), as the version plays it
machine_state: prepare
# a residual of at most 0.2 in each action component: at scale 1 and at learning_starts 0 the actor, following
# an untrained critic, fell from the script's 0.65 hit success to 0.07 at 10k steps (docs/training.md)
residual: {agent: baseline, scale: 0.2}
reward_scale: 0.001
constraint_weight: 1.0
n_envs: 1
vec_env: dummy
total_steps: 100000
torch_threads: 1
# the challenge distribution and the full reward (stage 3: the constraint term too) from the start: the script
# already prepares, and the residual must not trade constraint points for prepared pucks
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 100000, reward_stage: 3}]
curriculum_update_steps: 1000
evaluation: {episodes: 200, seed: 10000, every_steps: 10000, realism: ideal}
checkpoint: {every_steps: 10000, replay_buffer: true}
