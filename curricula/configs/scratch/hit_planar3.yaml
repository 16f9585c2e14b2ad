# The planar 3-DoF warm-up hit from scratch (issue 30; docs/training.md, "Learning from scratch"): SAC with
# SB3's defaults but the sizes of benchmarks/train.py, no script, clone, residual or demonstration. What makes it
# learn, each lever measured against the recipe before it (the lever table in docs/training.md):
# - the learner asks for a planar EE velocity (up to 1.5 m/s), which ATACOM makes safe, instead of a tangent-space
#   coordinate;
# - a training episode ends at the first hit, judged by playing on with the arm braking (the thesis's episode
#   design): the shot's progress toward the goal and the goal reach the learner on its hit step;
# - the reward: the thesis's approach term (Eq. 5.1, minus the EE-puck distance each step before the hit), the
#   puck's progress toward the goal after it, and the goal at a weight (0.05) that keeps its 2000 from drowning the
#   dense terms in the critic; at reward_scale 1, where these outweigh SAC's entropy bonus (at 0.001 a shot was
#   worth less than staying alive with a random policy);
# - 3 s training episodes (150 steps): a learner that has not hit by then starts again from a new puck;
# - the shipped ATACOM defaults (ee_x_upper 1.3, zeta_ee 4), not the iiwa14 agent's overrides (1.45, 20), under
#   which the planar arm left the EE box in 1-23 of 100 evaluation episodes (levers/hit_planar3-agent_atacom.yaml).
#   airhockey train hit --config curricula/configs/scratch/hit_planar3.yaml --seed 0 --out runs/scratch/hit_planar3-s0
skill: hit
robot: planar3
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
reward_weights: {ee_puck_distance: 1.0, puck_progress: 1.0, goal: 0.05}
atacom: {ee_x_upper: 1.3, zeta_ee: 4.0}
reward_scale: 1.0
n_envs: 1
vec_env: dummy
total_steps: 200000
torch_threads: 1
schedule:
  classes: {hard: {}}
  phases: [{hold: hard, steps: 200000, reward_stage: 3}]
evaluation: {episodes: 100, seed: 10000, every_steps: 20000, realism: ideal}
checkpoint: {every_steps: 25000, replay_buffer: true}
