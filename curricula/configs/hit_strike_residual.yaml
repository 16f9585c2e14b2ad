# The trained fast strike (issue 31): residual SAC (AnchoredSAC) on the striker's planned strike, paid for shot speed
# and aim at the hit (the seed's counter-attack reward, Eq. 5.5: 100 + 50 |v|^3) and for the goal, each episode
# ended at the first hit and judged by what it does (the thesis's episode design, §5.3.1):
#   airhockey train hit --config curricula/configs/hit_strike_residual.yaml --seed 0 --out runs/hit-strike-s0
#   airhockey export runs/hit-strike-s0 --out policies/checkpoints/hit_strike
# Everything else is hit_residual.yaml's recipe (docs/training.md, "Residual skills").
skill: hit
robot: iiwa14
algorithm: AnchoredSAC
algorithm_kwargs:
  learning_rate: 0.0001
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.99
  train_freq: 2
  gradient_steps: 1
  ent_coef: 0.001
  actor_delay: 5000
  anchor_weight: 0.05
  policy_kwargs: {net_arch: [128, 128]}
env: {realism: ideal, observe_weights: false}
observe_command: true
machine_state: hit
# the striker's controller (agent/versions/striker.yaml): the height as one equality row, the posture term yielding
atacom: {height_mode: equality, posture_scaling: true}
residual: {agent: striker, scale: 0.2}
# the speed at the hit (counter_hit), the aim as it leaves (shot_aim, 100 when on target, doubled here) and the
# goal (2000); the approach features are left out: the script approaches, the residual is paid for the shot
reward_weights: {goal: 1.0, counter_hit: 1.0, shot_aim: 2.0}
episode: {end_at_hit: true}
reward_scale: 0.001
constraint_weight: 1.0
n_envs: 1
vec_env: dummy
total_steps: 200000
torch_threads: 1
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 200000, reward_stage: 3}]
curriculum_update_steps: 1000
evaluation: {episodes: 200, seed: 10000, every_steps: 20000, realism: ideal}
checkpoint: {every_steps: 10000, replay_buffer: true}
