# Issue 33, question 3 (the seed's Fig. 6.3): which teacher helps the hit? The seven teachers of hit-teachers.yaml
# on the from-scratch iiwa14 hit recipe of row 21 (curricula/configs/scratch/levers/hit-planar.yaml: EE-velocity
# action, episodes that end at the judged hit, reward_scale 1, 3 s training episodes), 3 seeds each, 300k steps,
# control `none`.
# The teacher weighs the thesis's four hit features (§5.4; the only ones a teacher may weigh today, see
# curricula/config.py's teacher section): ee_progress, puck_progress, ee_speed, goal, as hyperspherical angles.
# Its target (what `none` trains on throughout, and what every arm is evaluated and exported observing) is the
# recipe's balance with the thesis's approach term: ee_progress 1, puck_progress 1, goal 0.05 (the goal's 2000 at
# full weight drowned the dense terms; docs/training.md, the lever table, rows 11-12). The recipe itself approaches
# with ee_puck_distance (off by default in the hit task, so no teacher's): whether `none` learns on ee_progress is
# not measured yet. Run its seed 0 alone first; it is the experiment's own run, which the experiment then resumes:
#   airhockey experiment curricula/experiments/hit-teachers-scratch.yaml --report-only   # writes the arms' configs
#   airhockey train hit --config runs/hit-teachers-scratch/none.yaml --seed 0 --out runs/hit-teachers-scratch/none/s0
#   airhockey experiment curricula/experiments/hit-teachers-scratch.yaml            # all 21 runs, resumable
# Budget: the recipe stood at 0.22 / 0.13 at 150k and 0.32 / 0.27 at 300k (seeds 0 / 1): 300k is where it passes
# 0.2. 21 runs x 300k steps; at the recipe's measured ~115 env steps/s per run (340k in 49 minutes beside another
# run), and the teacher's second evaluation pass (the return on the target coefficients, about as long as the
# evaluation), about 50 minutes a run: about 9 h 10 min on 2 cores (11 rounds), 50 min on 21.
config: ../configs/scratch/levers/hit-planar.yaml
steps: 300000
seeds: [0, 1, 2]
out: ../../runs/hit-teachers-scratch
control: none
changes:
  env: {observe_weights: true}   # the student observes the coefficients (merged: the recipe's horizon is kept)
  reward_weights: null           # the teacher sets the weights of its features
  teacher:
    name: none
    kwargs: {}
    features: [ee_progress, puck_progress, ee_speed, goal]
    target: {ee_progress: 1.0, puck_progress: 1.0, goal: 0.05}
    assign: episode
    smoothing: null
teachers:                        # the arms of hit-teachers.yaml, in its order
  - {name: none}                 # the target coefficients throughout: the seed's "without teacher"
  - {name: random}
  - {name: reward_ucb}
  - {name: lp_ucb}               # the seed's signed learning progress
  - {name: alp_gmm}
  - {name: discounted_ucb, kwargs: {signal: lp}}   # beyond the seed: a bandit that forgets old pulls
  - {name: lp_ucb, smoothing: {episodes: 10}, label: lp_ucb_smooth}   # the thesis' remedy for the shift
