# Issue 33, question 2 (the seed's Fig. 6.2): does starting the counter-attack from a defend policy help? The recipe
# curricula/configs/scratch/levers/counter_attack-from_defend.yaml started from the from-scratch defend's best model
# (its init_from: runs/scratch/defend-s0/best/model.zip, seed 0 of curricula/configs/scratch/defend.yaml) against
# the same recipe from scratch (init_from null, the control), 3 seeds each, 400k steps: the recipe from the defend
# rose to 0.20 by 100k and stayed at 0.13-0.25 to 700k (docs/training.md, "Counter-attack, from the scratch defend").
# The defend run must exist first (its best model is the start of from_defend):
#   airhockey train defend --seed 0 --out runs/scratch/defend-s0 --steps 750000      # the recipe's best was at 750k
# (the 400k run of 2026-12-25 started from the flat arm's seed 0 of defend-schedule.yaml instead, the same recipe and
# seed trained to 600k, its best 0.72 at 400k: runs/scratch/defend-s0 linked to that run folder)
#   airhockey experiment curricula/experiments/counter-init.yaml
#   airhockey experiment curricula/experiments/counter-init.yaml --report-only
# 6 runs x 400k steps; at the recipe's measured ~225 env steps/s per run (723k in 54 minutes beside another run),
# one run takes about 30 minutes: about 1 h 30 min on 2 cores (3 rounds of 2 runs), 30 min on 6. (from_defend is
# evaluated at step 0 too; the comparison uses the steps every run has, from 25k on.)
config: ../configs/scratch/levers/counter_attack-from_defend.yaml
steps: 400000
seeds: [0, 1, 2]
out: ../../runs/counter-init
control: from_scratch
arms:
  - {label: from_scratch, changes: {init_from: null}}
  - {label: from_defend, changes: {}}   # the base config's init_from: the scratch defend's best model
