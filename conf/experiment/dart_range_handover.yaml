# @package _global_
# DART students of the range table's handover planner (round nine, issue #53; ours): the
# range students' recipe (conf/experiment/dart_range.yaml: the teacher at the controls every
# step, a tenth of its moves made at random with its labels kept, the egocentric net with the
# failed-move, time and visited channels, 1500 episodes of 32 lock-step envs), their teacher
# the planner that heads the range table: the carry-on sweep's first pass of lanes (lanes 5,
# skip 2), then the fan's search (richest pull, distance cost 0.1): results/tuning/range.json.
#   python train.py +experiment=dart_range_handover seed=0
defaults:
  - dart_range
  - _self_

algo:
  teacher: handover
  teacher_carry_on: false  # a sweep teacher's flag; the handover's sweep carries on (options)
  teacher_options: {carry_on: true, lane_spacing: 5, skip_nats: 2.0, distance_cost: 0.1,
    pull: richest}
