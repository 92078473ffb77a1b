# @package _global_
# Reward alone with two drones sharing one belief (ours; issue #53): the round-two recipe
# (conf/experiment/ppo_reward_v2.yaml: the limit terminal, γ 0.999, 60-step rollouts, the
# egocentric net over 15×15 at 1, 3 and 7 cells, CleanRL's defaults, the learning rate
# annealed to 0) on the paper's prior and sensor with env.num_agents=2: one policy and one
# critic shared by the drones (each a row of the batch, on its own centred view of the shared
# belief, the other drone's cell as a channel), every drone's reward the team's entropy drop.
# No teacher, no planner, no imitation weights. Its length (6,144 episodes) was set from a timing
# pilot before any full run (two 384-episode runs side by side, one thread each: 4.8 episodes
# a second each), to keep 3 seeds inside issue #53's 5,400 s on this 2-core CPU.
# Choices on the validation maps of train.eval_seed; the test maps (eval.seed=0) only for
# the final row.
#   python train.py +experiment=ppo_drones2 seed=0
defaults:
  - ppo_reward_v2
  - _self_

env:
  num_agents: 2
train:
  episodes: 6144
