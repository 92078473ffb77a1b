# The multi-drone table (`make multiagent`; rl_mapping.experiments.multiagent): D = 1, 2, 4
# drones sharing one belief, every approach on the same held-out maps.
# The envs of `--sensor` (EnvConfig keys over the paper's env).
sensors:
  local: {}  # the paper's env
  range: {sensor: range, num_actions: 6}  # 5 cells, 90°, turning by 30°
# The planner rows (keys of rl_mapping.run.planners.PLANNERS; one that plans for one drone or
# one sensor says so by not running and is left out; the handover, for one drone, has a cell
# at D = 1 only), tuned per D where a grid exists.
planners: [handover, sweep_carry_on, frontier, frontier_nearest, myopic, infogain, frontier_classic,
  random]
# D → the setting of conf/table/tuning.yaml whose validation grid tuned its planners.
setting_of: {1: paper, 2: drones2, 4: drones4}
# D → the table and setting whose selected learned row (PPO from reward alone, round two, 3
# seeds, chosen on validation maps) is its round-two cell.
round_two: {1: [rl, paper], 2: [settings, drones2], 4: [settings, drones4]}
