# The settings table (`make reproduce-table PROFILE=settings`; rl_mapping.experiments.learned):
# agents trained by reward alone where hand-design is hard, each setting a recipe
# (conf/experiment/<recipe>.yaml) beside every planner tuned for it (conf/table/tuning.yaml).
# Choices on each setting's validation maps (train.eval_seed); its test maps (eval.seed 0)
# are read once per final row. Records: results/settings/<setting>/runs/.
settings:
  maze:
    # recipes: the first heads the setting (TRAIN=1 trains it); `records` is the folder
    # under results/settings/<setting>/ that keeps a recipe's runs' records (runs/), its
    # name by default. The first round's recipes
    # (ppo_maze, ppo_range) keep their shipped agents (models/) and records (<setting>/runs/,
    # reproduced by the tests); their rows are in results/settings/README.md, not re-run here
    # (27 evaluations of 1000 maps a setting).
    recipes:
      ppo_maze_prior_k3:
        label: "PPO from reward with the frontier as a prior (residual policy learning, κ = 3,
          5,120 episodes), otherwise the maze's round two (ours)"
        # how it acts: π, greedy or T = 0.3, the temperature its pilot's validation maps chose
        # (research/prior_trial.py: T = 0.3 +2.87, T = 0.6 +0.97 against the frontier)
        temperatures: [0.3]
      ppo_maze_v2:
        label: "PPO from reward alone on Prim's mazes, round two: the limit terminal, γ 0.999,
          60-step rollouts, egocentric net over 15×15 at 1, 3 and 7 cells (ours)"
    description: "Prim's mazes (`env.map=prims`), the local sensor, one drone"
  range:
    recipes:
      ppo_range_v2:
        label: "PPO from reward alone with the range sensor, round two: the limit terminal,
          γ 0.999, 60-step rollouts, egocentric net over 15×15 at 1, 3 and 7 cells (ours)"
    description: "the range sensor (`env.sensor=range env.num_actions=6`: 5 cells, 90°,
      occluded, turning by 30°) on the paper's prior, one drone"
  drones2:
    recipes:
      ppo_drones2_endgame:
        label: "PPO from reward with the team sweep as a prior, held to the sweep's lanes (κ 30
          on them, κ 3 after: residual policy learning of the end game, 5,120 episodes),
          otherwise the two-drone round two (ours)"
        # its pilot's validation maps chose T = 0.3 (research/prior_trial.py: T = 0.3 +0.034,
        # T = 0.6 −0.09 against the team sweep)
        temperatures: [0.3]
      ppo_drones2:
        label: "PPO from reward alone, two drones sharing one belief and one policy, round two:
          the limit terminal, γ 0.999, 60-step rollouts, egocentric net over 15×15 at 1, 3 and
          7 cells, the other drone as a channel (ours)"
    description: "two drones (`env.num_agents=2`) sharing one belief, the paper's prior and
      local sensor, each taking 300 steps; the team return is the shared belief's entropy drop"
  drones4:
    recipes:
      ppo_drones4:
        label: "PPO from reward alone, four drones sharing one belief and one policy: the
          two-drone round two with env.num_agents=4, 4,096 episodes (ours)"
    description: "four drones (`env.num_agents=4`) sharing one belief, the paper's prior and
      local sensor, each taking 300 steps; the team return is the shared belief's entropy drop"
# Sampling temperatures tried on the validation maps beside π itself and greedy
# (policy.temperature), as the rl table does; only the best is read on the test maps. A
# recipe's entry may name its own (`temperatures:`).
temperatures: [0.6]
# The planners' validation maps are levels on the curves and time-to marks, not choices: 200
# of them keep their cost (every planner, two settings, two map sets) within reach.
planner_validation_maps: 200
# The page's columns (rl_mapping.experiments.tables.LEARNED_COLUMNS, approach and signal first;
# all of them when this key is absent).
columns: [approach, signal, test, ci95, p10, seeds, validation, coverage, seconds, train_seconds]
