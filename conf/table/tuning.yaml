# Every setting's planners tuned like a learner's levers: each grid point evaluated on the
# setting's validation maps (eval.seed `validation_seed`), the best mean chosen; the test maps
# (eval.seed 0) are never read here. `make tune` writes results/tuning/<setting>.json (every
# point: mean, std, seconds a map) and results/tuning/README.md; the tables build each
# planner row from `base` + its chosen point (rl_mapping.run.tuning.tuned).
validation_seed: 1
maps: 200
settings:
  paper:  # the paper's prior and local sensor, one drone
    env: {}
    planners:
      horizon4:  # the no-net H=4 search with the richest pull and truncation
        base: {name: horizon, horizon: 4, pull: richest, truncate: true}
        grid: {distance_cost: [0.1, 0.2, 0.3, 0.5]}
      frontier:
        base: {name: frontier}
        grid: {distance_cost: [0.05, 0.1, 0.2]}
      sweep_carry_on:  # the setting's best planner: lane cells with little left in view skipped
        base: {name: sweep, carry_on: true}
        grid: {skip_nats: [0.0, 0.5, 1.0, 2.0, 3.0]}
      handover:  # the sweep's lanes (its tuned skip), then the H=4 search as horizon4 runs it
        base: {name: handover, carry_on: true, skip_nats: 2.0, horizon: 4, pull: richest,
          truncate: true}
        grid: {distance_cost: [0.1, 0.2, 0.3, 0.5]}  # 0.3 was the edge
  maze:  # Prim's mazes; planners read the maze family's lattice prior (maps.cell_prior)
    env: {map: prims}
    planners:
      frontier:
        base: {name: frontier}
        grid: {distance_cost: [0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.4]}
      sweep_carry_on:
        base: {name: sweep, carry_on: true}
        grid: {lane_spacing: [2, 3, 4]}
      horizon:
        base: {name: horizon}
        grid: {distance_cost: [0.05, 0.1, 0.3]}
      handover:  # the sweep's lanes, then the search with the richest pull
        base: {name: handover, carry_on: true, pull: richest}
        grid: {lane_spacing: [3, 4], distance_cost: [0.1, 0.3, 0.6, 1.0]}  # 0.3 was the edge
  range:  # the fan sensor (5 cells, 90°, occluded, turning by 30°)
    env: {sensor: range, num_actions: 6}
    planners:
      sweep_carry_on:  # the setting's best planner: lane cells with little left in view skipped
        base: {name: sweep, carry_on: true}
        grid: {lane_spacing: [4, 5, 6, 7], skip_nats: [0.0, 1.0, 2.0, 3.0]}
      sweep:
        base: {name: sweep}
        grid: {lane_spacing: [4, 5, 6, 7]}
      oracle_sweep:
        base: {name: oracle_sweep, carry_on: true}
        grid: {lane_spacing: [4, 5, 6]}
      horizon:  # the fan's search: 6 actions, the fan read where its line of sight is free
        base: {name: horizon}
        grid: {pull: [nearest, richest], distance_cost: [0.05, 0.1, 0.2, 0.3]}
      handover:  # the sweep's first pass of lanes (its tuned skip), then the fan's search
        base: {name: handover, carry_on: true, skip_nats: 2.0, pull: richest}
        # then the H = 4 search (4.6× the cost a map: research/handover_switch.py) at the
        # lanes the H = 3 grid chose (its cost 0.2 was the edge; 0.3 added before choosing)
        grid: [{lane_spacing: [4, 5, 6], distance_cost: [0.05, 0.1, 0.2]},
          {lane_spacing: [5], horizon: [4], truncate: [true], distance_cost: [0.1, 0.2, 0.3]}]
    # planner rows this setting's tables do not run, each with why (the row says it)
    not_run:
      horizon4: "H = 4 with the fan's 6 actions scores 750 sequences a step, ~2.8 s a map on
        2 cores (an hour for the test maps); the H = 3 search (the next row) is tuned"
  drones2:  # two drones sharing one belief, the paper's prior and sensor
    env: {num_agents: 2}
    planners:
      sweep_carry_on:  # the lanes split between the drones (planners.team_lanes)
        base: {name: sweep, carry_on: true}
        grid: {lane_spacing: [2, 3, 4]}
      sweep:  # the setting's best planner: its lanes tuned too
        base: {name: sweep}
        grid: {lane_spacing: [2, 3, 4]}
      frontier:  # targets assigned drone by drone (planners.assigned_moves)
        base: {name: frontier}
        grid: {claim_radius: [0, 2, 4], distance_cost: [0.02, 0.05, 0.1, 0.2]}
  drones4:
    env: {num_agents: 4}
    planners:
      sweep_carry_on:
        base: {name: sweep, carry_on: true}
        grid: {lane_spacing: [2, 3, 4]}
      sweep:  # drones2's best planner: its lanes tuned here too
        base: {name: sweep}
        grid: {lane_spacing: [2, 3, 4]}
      frontier:
        base: {name: frontier}
        grid: {claim_radius: [0, 2, 4], distance_cost: [0.005, 0.01, 0.02, 0.05, 0.1, 0.2]}  # 0.02 was the edge
