# Issue 33, question 1 (the seed's Fig. 6.1): does the reverse schedule (hard -> easy -> medium -> hard) help the
# from-scratch defend against the challenge distribution throughout? The recipe curricula/configs/scratch/defend.yaml
# (flat, the control) against the same recipe under schedules/defend-reverse-600k.yaml (the reverse schedule scaled
# to this budget, reward stage 3 throughout in both arms), 3 seeds each, 600k steps: the recipe's two seeds stood at
# 0.72 / 0.38 at 400k and 0.86 / 0.60 at 600k (docs/training.md, "Defend"), so both arms can learn inside it.
#   airhockey experiment curricula/experiments/defend-schedule.yaml            # resumable: run it again to continue
#   airhockey experiment curricula/experiments/defend-schedule.yaml --report-only   # results JSON, table, figure
# 6 runs x 600k steps; at the recipe's measured ~265 env steps/s per run (875k in about 55 minutes, two runs side
# by side), one run takes about 38 minutes: about 1 h 55 min on 2 cores (3 rounds of 2 runs), 38 min on 6.
config: ../configs/scratch/defend.yaml
steps: 600000
seeds: [0, 1, 2]
out: ../../runs/defend-schedule
control: flat
arms:
  - {label: flat, changes: {}}       # the recipe's schedule: the challenge distribution throughout
  - {label: reverse, changes: {schedule: schedules/defend-reverse-600k.yaml}}
