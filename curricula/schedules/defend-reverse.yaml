# The reverse schedule of the seed's defend training (thesis Fig. 6.1): the challenge distribution first, then easy,
# medium and the challenge distribution again, each move along the sigmoid of Eq. 5.3. World frame (x > 0: the
# opponent's half); `hard: {}` is the defend task's own distribution (x 0.29-0.65, speed 1-3, angle +-0.5, spin +-10).
classes:
  easy: {x: [0.70, 0.90], speed: [1.0, 2.0], angle: [-0.2, 0.2], spin: [-2.0, 2.0]}
  medium: {x: [0.45, 0.90], speed: [1.0, 2.5], angle: [-0.35, 0.35], spin: [-6.0, 6.0]}
  hard: {}
phases:
  - {hold: hard, steps: 50000, reward_stage: 1}
  - {move: [hard, easy], steps: 10000}
  - {hold: easy, steps: 50000}
  - {move: [easy, medium], steps: 20000, reward_stage: 2}
  - {hold: medium, steps: 50000}
  - {move: [medium, hard], steps: 20000, reward_stage: 3}
  - {hold: hard, steps: 100000}
