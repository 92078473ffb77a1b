# @package _global_
# Reward with the sweep as a prior, held to the sweep's lanes (ours; issue #53): the two-drone
# sweep-prior recipe (conf/experiment/ppo_drones2_prior.yaml: residual policy learning on the
# team sweep at lane_spacing 2, κ 3), but while a drone still has lane cells left its κ is 30
# (algo.prior_weight_lanes: π of any other move ≤ e^−30), so each team flies the sweep's lanes
# and learns by reward alone only where the sweep hands over to its gain frontier.
# Why, measured before this recipe (100 validation maps, eval.seed 1; `python -m
# research.sweep_end_game`): 80% of the team sweep's drones are on their lanes at step 200,
# 1.5% at step 240; the last 60 steps gain 12.1 of the 28.7 nats left at step 240, and 16.6
# nats stay (11.6 in free cells, 5.0 in buildings). The prior pilot's agent lost 4.21 from
# π over the whole episode but 0.75 held to the lanes: most of its sampling cost was on them.
# 5,120 episodes a seed (the maze's): three inside issue #53's 5,400 s if a seed takes ≤ 1,800 s.
# Rule set before the pilot (as for every prior pilot): adopted only if a way of acting beats the
# sweep, paired on 200 validation maps, by more than its standard error. Piloted (seed 0, 1,283 s;
# results/settings/drones2/prior_trial.json): T 0.3 +0.034 ± 0.026 (3 of 200 maps better),
# greedy ±0 (the sweep's every move), T 0.6 −0.09 ± 0.23, π −1.47 ± 0.31. T 0.3 passes the
# rule, by a hair: adopted; seeds 1 and 2 trained alone one after the other, as the pilot was.
#   python -m research.prior_trial ppo_drones2_endgame     # the pilot (seed 0)
#   python train.py +experiment=ppo_drones2_endgame seed=0
defaults:
  - ppo_drones2_prior
  - _self_

algo:
  prior_weight_lanes: 30.0
train:
  episodes: 5120
