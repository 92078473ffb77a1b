# The reward-alone table (`make reproduce-table PROFILE=rl`; rl_mapping.experiments.learned
# reads this file, as it reads conf/table/settings.yaml). Every choice of a recipe (its levers,
# its length, how its agent acts) was read off the validation maps of its train.eval_seed;
# Table 1's maps (eval.seed 0) are the test set, read once per final row.
#
# One setting, the paper's. recipes: conf/experiment/<name>.yaml; the first heads the table
# (TRAIN=1 trains it, cached runs reused), the others come as their shipped agents
# (models/<name>/seed<s>/). `label` is the row's, `records` the folder under results/rl/ that
# keeps its runs' records (runs/); `folder: .` keeps the setting's records in results/rl/
# itself, not in results/rl/paper/.
settings:
  paper:
    description: "the paper's prior, local sensor and one drone: Table 1's setting"
    folder: .
    # The validation returns a learned curve is timed to: myopic, the frontier planner and the
    # carry-on sweep on Table 1's maps (the issue's marks; study.PAPER_MARKS reads them here).
    marks: {myopic: 251.15, frontier: 317.06, sweep_carry_on: 336.53}
    recipes:
      ppo_reward_v2_long2:
        label: "PPO from reward alone, round two carried on twice: each seed 8,960 episodes more
          from its carried-on weights, the learning rate 3e-5 annealed to 0 again (ours)"
        records: ppo_reward_v2_long2
      ppo_reward_v2_long:
        label: "PPO from reward alone, round two carried on: each seed 8,960 episodes more from its
          weights, the learning rate 3e-5 annealed to 0 again (ours)"
        records: ppo_reward_v2_long
      ppo_reward_v2:
        label: "PPO from reward alone, round two: the limit terminal, γ 0.999, 60-step rollouts,
          egocentric net over 15×15 at 1, 3 and 7 cells, CleanRL's defaults, lr annealed to 0 (ours)"
        records: ppo_reward_v2
      ppo_reward:
        label: "PPO from reward alone, egocentric net + failed-move, time and visited channels (ours)"
        records: .
# Sampling temperatures tried on the validation maps beside π itself and greedy
# (policy.temperature; results/rl/README.md item 8); only the best is read on the test maps.
temperatures: [0.8, 0.6, 0.4]
# Levers tried against the first recipe (levers_of), each its overrides on top of it:
# `python train.py +experiment=ppo_reward seed=S <overrides>`, its eval.json and
# train_returns.json kept in results/rl/levers/<name>/seed<s>/, shown beside the recipe's
# validation curve at the same episodes. The recipe before PPO at scale (results/rl/README.md
# item 9) is the lever envs32; the levers tried on it carry its overrides (32 envs, 4
# minibatches).
levers_of: ppo_reward
levers:
  envs32: [train.num_envs=32, algo.minibatches=4, train.episodes=8960]
  lr3e-4: [train.num_envs=32, algo.minibatches=4, train.lr=3e-4]
  # The recipe's curves sat at ~300 from episode 1920 to 4480 and rose only once the learning
  # rate halved at 5000: halve it every 2500 episodes instead, in 8000 episodes (saves 7000
  # and 8000 averaged) to stay inside the budget.
  lr-halve2500: [train.num_envs=32, algo.minibatches=4, train.lr_decay_every=2500,
    train.episodes=8000]
# The page's extras: the ceiling (policies/bound.py) beside the best planner, and the end game
# (entropy removed by step t, the selected agent against the best planner: end_game.png).
ceiling: true
end_game: true
