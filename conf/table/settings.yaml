# The settings table (`make reproduce-table PROFILE=settings`; rl_mapping.experiments.settings):
# agents trained by reward alone where hand-design is hard, each setting a recipe
# (conf/experiment/<recipe>.yaml) beside every planner tuned for it (conf/table/tuning.yaml).
# Choices on each setting's validation maps (train.eval_seed); its test maps (eval.seed 0)
# are read once per final row. Records: results/settings/<setting>/runs/.
settings:
  maze:
    recipe: ppo_maze
    label: "PPO from reward alone on Prim's mazes (ours)"
    description: "Prim's mazes (`env.map=prims`), the local sensor, one drone"
  range:
    recipe: ppo_range
    label: "PPO from reward alone with the range sensor (ours)"
    description: "the range sensor (`env.sensor=range env.num_actions=6`: 5 cells, 90°,
      occluded, turning by 30°) on the paper's prior, one drone"
# The planners' validation maps are levels on the curves and time-to marks, not choices: 200
# of them keep their cost (every planner, two settings, two map sets) within reach.
planner_validation_maps: 200
