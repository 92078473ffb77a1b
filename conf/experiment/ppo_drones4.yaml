# @package _global_
# Reward alone with four drones sharing one belief (ours; issue #53): the two-drone recipe
# (conf/experiment/ppo_drones2.yaml: the round-two recipe, one policy and one critic shared by
# the drones, each a row of the batch on its own centred view of the shared belief, the other
# drones' cells as a channel, every drone's reward the team's entropy drop) with
# env.num_agents=4. No teacher, no planner, no imitation weights. Its length (4,096 episodes)
# was set from a timing pilot before any full run (two 256-episode runs side by side, one
# thread each: 2.46 episodes a second each, so ~3.3 alone on both cores), to keep 3 seeds,
# trained one after the other, inside issue #53's 5,400 s on this 2-core CPU. Choices on the
# validation maps of train.eval_seed; the test maps (eval.seed=0) only for the final row.
#   python train.py +experiment=ppo_drones4 seed=0
defaults:
  - ppo_drones2
  - _self_

env:
  num_agents: 4
train:
  episodes: 4096
