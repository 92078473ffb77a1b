# The beyond table's learned rows (`make reproduce-table PROFILE=beyond`;
# rl_mapping.experiments.beyond), in the table's order: each row's label, the folder of its
# records (results/beyond/runs/<records>/seed<s>/), its signal, the models/ folder of its
# shipped weights (absent: a lever whose weights were not shipped) and, for a search row, the
# search it acts with (`timed` or `plain`: beyond_runs.TIMED, SEARCH). The labels' numbers
# are the recipes' (ENSEMBLE = 5, SMALL_ENSEMBLE = 3, TIMED and SEARCH): tests/experiments/
# test_beyond.py holds them to those.
rows:
  dart_ensemble_timed_search:
    label: "5 DART students acting as one + a timed horizon-4 search (weight 1 → 4 over the
      episode, richest-window pull; ours)"
    signal: imitation+search
    search: timed
  dart_ensemble_search:
    label: "5 DART students acting as one + a horizon-4 search on their logits (weight 2; ours)"
    signal: imitation+search
    search: plain
  dart_ensemble:
    label: "5 DART students acting as one (ours)"
    signal: imitation
    weights: dart_ensemble
  dart_search_ensemble:
    label: "5 DART students fine-tuned towards the second row's search (expert iteration),
      acting as one without it (ours)"
    signal: imitation+search
    weights: dart_search_ensemble
  dart_ensemble3:
    label: "3 DART students acting as one (ours)"
    signal: imitation
    weights: dart_ensemble3
  dart:
    label: "DART(carry-on sweep) + egocentric net + failed-move, time and visited channels (ours)"
    signal: imitation
    weights: dart
  dagger:
    label: "DAgger(horizon) + egocentric net + failed-move and time channels (ours)"
    signal: imitation
    weights: dagger
  dagger_two_channels:
    label: "DAgger(horizon) + egocentric net, the paper's two channels (ours)"
    signal: imitation
    records: two_channels
  dagger_ppo:
    label: "DAgger(horizon) + PPO fine-tuning, 1024 episodes (ours)"
    signal: imitation+reward
    records: ppo
# The planner rows (keys of run.planners.PLANNERS), at their defaults: the paper's tuning.
planners: [oracle_sweep, sweep_carry_on, sweep, horizon4, horizon, frontier, frontier_classic,
  myopic, random]
