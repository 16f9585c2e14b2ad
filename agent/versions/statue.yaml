name: statue
version: 1
description: Holds its initial pose (the floor of the league).
factory: agent.simple:build_hold_agent
interpolation_order: 3
params: {}
