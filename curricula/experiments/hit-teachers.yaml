# The teacher comparison of issue 14 (the seed's Fig. 6.3) on hit (iiwa14, ideal): every teacher at equal steps,
# 3 seeds each, two runs at a time on two cores (docs/training.md, "Automatic curriculum (teachers)"):
#   airhockey experiment curricula/experiments/hit-teachers.yaml            # resumable: run it again to continue
#   airhockey experiment curricula/experiments/hit-teachers.yaml --ray auto # each run a Ray task
config: ../configs/hit_teacher.yaml
steps: 300000
seeds: [0, 1, 2]
out: ../../runs/hit-teachers
teachers:
  - {name: none}            # the target coefficients (the goal alone) throughout: the seed's "without teacher"
  - {name: random}
  - {name: reward_ucb}
  - {name: lp_ucb}          # the seed's signed learning progress
  - {name: alp_gmm}
  # beyond the seed: a bandit that forgets old pulls, for the teacher's non-stationary bandit
  - {name: discounted_ucb, kwargs: {signal: lp}}
  # the thesis' remedy for the distribution shift: LP-UCB whose coefficients turn toward each proposal over 10
  # episodes (at most 9 degrees an episode)
  - {name: lp_ucb, smoothing: {episodes: 10}, label: lp_ucb_smooth}
