# The seed's reverse schedule (thesis Fig. 6.1; curricula/schedules/defend-reverse.yaml) scaled to the from-scratch
# defend's 600k-step budget (curricula/experiments/defend-schedule.yaml): every phase twice as long as the 300k
# original (hard 100k, a move to easy 20k, easy 100k, a move to medium 40k, medium 100k, a move back to the
# challenge distribution 40k, hard 200k), each move along the sigmoid of Eq. 5.3. The reward stays at stage 3
# throughout, as in the recipe (curricula/configs/scratch/defend.yaml), so that against the recipe's flat schedule
# the comparison measures the initial-state ranges alone. World frame (x > 0: the opponent's half); `hard: {}` is
# the defend task's own distribution (x 0.29-0.65, speed 1-3, angle +-0.5, spin +-10).
classes:
  easy: {x: [0.70, 0.90], speed: [1.0, 2.0], angle: [-0.2, 0.2], spin: [-2.0, 2.0]}
  medium: {x: [0.45, 0.90], speed: [1.0, 2.5], angle: [-0.35, 0.35], spin: [-6.0, 6.0]}
  hard: {}
phases:
  - {hold: hard, steps: 100000, reward_stage: 3}
  - {move: [hard, easy], steps: 20000}
  - {hold: easy, steps: 100000}
  - {move: [easy, medium], steps: 40000}
  - {hold: medium, steps: 100000}
  - {move: [medium, hard], steps: 40000}
  - {hold: hard, steps: 200000}
