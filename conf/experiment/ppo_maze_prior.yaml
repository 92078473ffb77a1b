# @package _global_
# Reward with a planner prior on Prim's mazes (ours; issue #53): residual policy learning (Silver
# et al. 2018) on the setting's best planner. π ∝ exp(logits + κ · onehot(the prior-aware
# frontier's move)), κ = 5, the frontier at the options its validation grid chose
# (results/tuning/maze.json: distance_cost 0.02). The net's policy head starts near 0, so the
# agent starts as the frontier with a few % of its moves elsewhere and learns by reward alone
# where to leave it; the frontier runs every step beside the net and is told the move made.
# Otherwise the round-two maze recipe (conf/experiment/ppo_maze_v2.yaml); the critic alone learns
# for the first 20 updates. Its length (3,072 episodes) was timed by its κ = 3 pilot: 896 s beside
# another run, so 3 seeds fit issue #53's 5,400 s. Piloted at κ = 3 only (research/prior_trial.py;
# not adopted). Choices on the validation maps of train.eval_seed; the test maps (eval.seed=0)
# only for the final row.
#   python train.py +experiment=ppo_maze_prior seed=0
defaults:
  - ppo_maze_v2
  - _self_

algo:
  prior: frontier
  prior_weight: 5.0
  prior_options: {distance_cost: 0.02}
  warmup_updates: 20
train:
  episodes: 3072
