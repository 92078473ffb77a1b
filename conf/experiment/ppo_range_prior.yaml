# @package _global_
# Reward with a planner prior, the range sensor (ours; issue #53): residual policy learning
# (Silver et al. 2018) on the setting's best planner. π ∝ exp(logits + κ · onehot(the carry-on
# sweep's move)), κ = 5, the sweep at the options its validation grid chose
# (results/tuning/range.json: lane_spacing 5). The net's policy head starts near 0 (orthogonal,
# gain 0.01), so the agent starts as the sweep with ~3% of its moves elsewhere (5 / (e⁵ + 5)) and
# learns by reward alone where to leave it; the sweep runs every step beside the net and is told
# the move made. Otherwise the round-two range recipe (conf/experiment/ppo_range_v2.yaml); the
# critic alone learns for the first 20 updates (a fresh critic's advantages would push the policy
# off the planner at random). Its length (5,120 episodes) was set from a 256-episode timing run
# before any full run, to keep 3 seeds inside issue #53's 5,400 s: its pilot took 935 s beside
# another run. Piloted (κ 5 and 3, research/prior_trial.py), not adopted. Choices on the
# validation maps of train.eval_seed; the test maps (eval.seed=0) only for the final row.
#   python train.py +experiment=ppo_range_prior seed=0
defaults:
  - ppo_range_v2
  - _self_

algo:
  prior: sweep
  prior_weight: 5.0
  prior_options: {carry_on: true, lane_spacing: 5}
  warmup_updates: 20
train:
  episodes: 5120
