# @package _global_
# The maze's planner-prior recipe at κ = 3 and 5,120 episodes (ours; issue #53): residual
# policy learning (Silver et al. 2018) on the prior-aware frontier, π ∝ exp(logits + 3 ·
# onehot(the frontier's move)), otherwise conf/experiment/ppo_maze_prior.yaml. Its pilot (seed
# 0, research/prior_trial.py, results/settings/maze/prior_trial.json) beat the frontier on 200
# validation maps sampling at T = 0.3 by +2.87 ± 1.95 (the agent minus the planner, map for
# map), past the rule set before any pilot (one standard error), so its other seeds were
# trained. 1,408 s a seed alone on this 2-core CPU: 3 seeds inside issue #53's 5,400 s.
# Choices on the validation maps of train.eval_seed; the test maps (eval.seed=0) only for the
# final row.
#   python train.py +experiment=ppo_maze_prior_k3 seed=0
defaults:
  - ppo_maze_prior
  - _self_

algo:
  prior_weight: 3.0
train:
  episodes: 5120
