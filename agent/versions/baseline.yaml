name: baseline
version: 1
description: Hierarchical FSM (home, defend, counter-attack, hit, prepare) over scripted skills through ATACOM.
factory: agent.hierarchical:build_agent
interpolation_order: 3
# Every parameter's default is this version's value (docs/agent.md lists them; docs/experiments/ says why).
params: {}   # `airhockey fsm baseline` prints the strategy's thresholds
checkpoints: []
