# Counter-attack (thesis §5.3.3), started from a defend policy: the same task classes as defend-reverse.yaml, from
# easy to the challenge distribution along the sigmoid of Eq. 5.3, the reward stages following.
classes:
  easy: {x: [0.70, 0.90], speed: [1.0, 2.0], angle: [-0.2, 0.2], spin: [-2.0, 2.0]}
  medium: {x: [0.45, 0.90], speed: [1.0, 2.5], angle: [-0.35, 0.35], spin: [-6.0, 6.0]}
  hard: {}
phases:
  - {hold: easy, steps: 50000, reward_stage: 1}
  - {move: [easy, medium], steps: 20000, reward_stage: 2}
  - {hold: medium, steps: 50000}
  - {move: [medium, hard], steps: 20000, reward_stage: 3}
  - {hold: hard, steps: 160000}
