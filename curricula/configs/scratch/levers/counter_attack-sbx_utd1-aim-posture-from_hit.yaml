# Lever: the counter-attack started from the from-scratch hit, as the seed's started from its defend.
# levers/counter_attack-sbx_utd1-aim-posture.yaml (row 35) with init_from the best model of the iiwa14 hit trained from
# scratch on the posture action (levers/hit-sbx_utd1-aim-posture.yaml, row 33: 0.69 on its evaluation episodes, 0.913
# of its shots on target): its strike aims, which neither the defend start (row 23: 76 % of shots wide) nor a start from
# nothing (rows 30, 35) learned. The same learner, action and observation as that hit run, so its weights load.
#   airhockey train counter_attack --config curricula/configs/scratch/levers/counter_attack-sbx_utd1-aim-posture-from_hit.yaml --seed 0 --out runs/scratch/CH-s0
skill: counter_attack
robot: iiwa14
algorithm: SBX_SAC
algorithm_kwargs:
  learning_rate: 0.0003
  buffer_size: 500000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.99
  train_freq: 1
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
init_from: ../../../../runs/scratch/HQ-s0/best/model.zip
