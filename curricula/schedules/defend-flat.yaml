# No curriculum over the initial states: the defend task's challenge distribution ("hard") from the start, with the
# reward stages switched at the same steps as in defend-reverse.yaml (stage 2 at 110k, stage 3 at 180k), so that a
# comparison of the two measures the range curriculum alone.
classes:
  hard: {}
phases:
  - {hold: hard, steps: 110000, reward_stage: 1}
  - {hold: hard, steps: 70000, reward_stage: 2}
  - {hold: hard, steps: 120000, reward_stage: 3}
