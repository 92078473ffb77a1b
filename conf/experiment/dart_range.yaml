# @package _global_
# DART students of the range sensor's carry-on sweep (round eight, issue #53; ours): the beyond
# table's students (conf/experiment/dart.yaml: the teacher at the controls every step, a tenth
# of its moves made at random with its labels kept, the egocentric net with the failed-move,
# time and visited channels, 1500 episodes of 32 lock-step envs) with the range sensor, their
# teacher the sweep as the range table runs it (lanes 5 apart, lane cells with under 2 nats in
# view skipped: results/tuning/range.json). The row they are for acts with the fan's horizon
# search on their logits (evaluate.py policy.search_weight=…), as the beyond table's does.
#   python train.py +experiment=dart_range seed=0
defaults:
  - dart
  - _self_

env:
  sensor: range
  num_actions: 6
train:
  eval_seed: 1  # its held-out curve on the validation maps (dart.yaml's, the beyond table's: 0)
algo:
  teacher_options: {lane_spacing: 5, skip_nats: 2.0}
