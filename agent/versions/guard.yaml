name: guard
version: 1
description: Guards its goal line, following the puck's predicted crossing point; never attacks.
factory: agent.simple:build_goal_guard
interpolation_order: 3
params: {}   # agent.simple.GoalGuardParams at their defaults
