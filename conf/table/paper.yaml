# Table 1's profiles (`make reproduce-table PROFILE=<name>`; rl_mapping.experiments.reproduce
# reads this file). PROFILE=paper trains the recipes conf/experiment/paper_<arch>.yaml (the
# paper's budget; its ResNet only on a GPU). The other profiles are budgets per arch: training
# episodes, held-out maps for the learned agent, lock-step envs (1: the paper's single env),
# and a `note` shown in the row; `cpu:` replaces an arch's budget on a machine without a GPU.
# A budget of 0 episodes is a row that is not trained, its note saying why.
paper_recipes: {mlp: paper_mlp, cnn: paper_cnn, resnet: paper_resnet}
paper_cpu:
  resnet: {episodes: 0, eval_episodes: 0, note: "not run: the paper's 10k-episode budget needs a GPU"}
budgets:
  quick:  # ours: 16 lock-step envs, 16× fewer updates than the paper's
    mlp: {episodes: 2000, eval_episodes: 1000, num_envs: 16}
    cnn: {episodes: 2500, eval_episodes: 1000, num_envs: 16}
    resnet: {episodes: 500, eval_episodes: 1000, num_envs: 16}
    cpu:
      resnet: {episodes: 16, eval_episodes: 20, note: "a CPU-sized smoke run", num_envs: 16}
  smoke:  # for the tests: every code path in seconds
    mlp: {episodes: 16, eval_episodes: 20, num_envs: 8}
    cnn: {episodes: 16, eval_episodes: 20, num_envs: 8}
    resnet: {episodes: 0, eval_episodes: 0, note: smoke}
# The paper's Table 1 as printed (SPEC.md): mean and std of each approach's return, nats.
printed:
  resnet: [254.87, 47.26]
  cnn: [201.20, 47.25]
  mlp: [184.61, 75.75]
  myopic: [251.07, 29.2]
  random: [92.19, 23.84]
# Table 1's planner rows, in its order (keys of rl_mapping.run.planners.PLANNERS), each at the
# options the paper env's validation grid chose (conf/table/tuning.yaml).
planners: [oracle_sweep, sweep_carry_on, sweep, horizon4, horizon, handover, frontier,
  frontier_classic, myopic, infogain, random]
