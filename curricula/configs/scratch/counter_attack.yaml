# The counter-attack from scratch, the default recipe of `airhockey train counter_attack` (issue 30; docs/training.md
# row 39, "Counter-attack, from the hit"): started from the best model of the from-scratch hit (scratch/hit.yaml, the
# default hit recipe), as the seed started its counter-attack from its defend policy; so no script, clone, residual
# or demonstration is in the loop. The hit's learner (SB3 SAC, one update every 2 steps), action (posture) and
# observation, so its weights load; the counter-attack task's reward (approach, Eq. 5.5's hit 100 + 50|v|^3, goal,
# far-rim miss, conceded goal) with the shot's aim term shot_aim at 2, reward_scale 0.1, on episodes that end at the
# hit, judged by playing on with the arm braking (§5.1-5.2). Row 36 is this recipe on SBX. 0.268 and 0.346 in the
# version scratch's machine (2 seeds, bests at 425k and 325k).
#   airhockey train hit --config curricula/configs/scratch/hit.yaml --seed 0 --out runs/scratch/hit-s0 --steps 300000
#   airhockey train counter_attack --config curricula/configs/scratch/counter_attack.yaml --seed 0 \
#     --out runs/scratch/counter_attack-s0 --steps 450000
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
action: {interface: ee_velocity_posture, speed_max: 1.5, posture_joints: [1, 3, 5], posture_range: 0.6}
episode: {end_at_hit: true, judge_steps: 150}
reward_weights: {ee_puck_distance: 1.0, counter_hit: 1.0, counter_goal: 1.0, counter_miss: 1.0, counter_conceded: 1.0, shot_aim: 2.0}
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
init_from: ../../../runs/scratch/hit-s0/best/model.zip
