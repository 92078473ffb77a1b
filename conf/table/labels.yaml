# The approaches' labels in every table (rl_mapping.experiments reads this file): a row's
# own label wins (a planner's carries the options its tuning chose); a learned recipe's is
# in its table's spec.
labels:
  resnet: "ResNet"
  cnn: "CNN-MLP"
  mlp: "MLP"
  ppo_round_two: "PPO, round two: each D's row the one its table chose on validation maps (the
    rl and settings tables; ours)"
  myopic: "Myopic"
  infogain: "Info gain (exact, ours)"
  frontier_classic: "Frontier, first rule (Yamauchi, ours)"
  frontier: "Frontier (prior-aware, collision memory, gain − distance; ours)"
  frontier_nearest: "Frontier, each drone to its nearest new cell (ours)"
  sweep: "Sweep (boustrophedon lanes, then frontier; ours)"
  sweep_carry_on: "Sweep, carrying on past the lane cells a detour skipped (ours)"
  horizon4: "Receding horizon H=4, richest-window pull, truncated at the end (ours)"
  horizon: "Receding horizon H=3 (ours)"
  handover: "Sweep's first pass of lanes, then the receding-horizon search (ours)"
  oracle_sweep: "Oracle sweep (knows the true map)"
  random: "Random"
