# The beyond table (`make reproduce-table PROFILE=beyond`; rl_mapping.experiments.beyond reads
# this file): a learned agent against every hand-made policy on Table 1's maps.
#
# The recipe (conf/experiment/<recipe>.yaml): DART imitation of the carry-on sweep. TRAIN=1
# trains `ensemble` × SEEDS of its students (cached runs reused) and puts them together as the
# `ensembles` below; every other row comes as its shipped agents (models/<agents>/seed<s>/),
# or, without shipped weights, as its committed records, as the rl and settings tables' older
# recipes do (each recipe's seed trains with `python train.py +experiment=<recipe> seed=S`).
recipe: dart
ensemble: 5
# models/<name>/seed<e>/ensemble.json: students eK … eK + K − 1 of the recipe acting as one
# (nets.Ensemble, the mean of their logits), K the size.
ensembles: {dart_ensemble: 5, dart_ensemble3: 3}
# The search rows' acting options (learners.acting.Searched; evaluate.py's policy.*): each
# ensemble's logits + search_weight × the horizon planner's score of each first move, `horizon`
# moves ahead; no training of their own. Chosen on the validation maps (results/beyond/
# trials.md). `timed` re-times it: β from 1 at the first step to 4 at the last, the terminal
# pull towards the richest unread window, the last steps planning only the moves left.
searches:
  plain: {search_weight: 2.0, horizon: 4, distance_cost: 0.3}
  timed: {search_weight: 1.0, search_weight_final: 4.0, horizon: 4, distance_cost: 0.3,
    pull: richest, truncate: true}
# The learned rows, in the table's order: each row's label and signal; `agents`, the models/
# folder of its shipped weights (absent: a lever whose weights were not shipped, read from its
# records); `recipe`, the one it was trained by (its env; default the table's); `search`, the
# search a search row acts with; `greedy`, a greedy row beside it; `records`, its folder under
# results/beyond/runs/ (default its name); `selected_on`, where its own settings were chosen
# (default the test maps, eval.seed 0: these recipes were chosen before the validation
# protocol; 1: the validation maps, on students chosen on the test maps). The labels' numbers
# are the recipes': tests/experiments/test_beyond.py holds them to those.
rows:
  dart_ensemble_timed_search:
    label: "5 DART students acting as one + a timed horizon-4 search (weight 1 → 4 over the
      episode, richest-window pull; ours)"
    signal: imitation+search
    agents: dart_ensemble
    search: timed
    selected_on: 1
  dart_ensemble_search:
    label: "5 DART students acting as one + a horizon-4 search on their logits (weight 2; ours)"
    signal: imitation+search
    agents: dart_ensemble
    search: plain
    selected_on: 1
  dart_ensemble:
    label: "5 DART students acting as one (ours)"
    signal: imitation
    agents: dart_ensemble
  dart_search_ensemble:
    label: "5 DART students fine-tuned towards the second row's search (expert iteration),
      acting as one without it (ours)"
    signal: imitation+search
    agents: dart_search_ensemble
    recipe: dart_search
    selected_on: 1
  dart_ensemble3:
    label: "3 DART students acting as one (ours)"
    signal: imitation
    agents: dart_ensemble3
  dart:
    label: "DART(carry-on sweep) + egocentric net + failed-move, time and visited channels (ours)"
    signal: imitation
    agents: dart
    greedy: true
  dagger:
    label: "DAgger(horizon) + egocentric net + failed-move and time channels (ours)"
    signal: imitation
    agents: dagger
    recipe: dagger_horizon
    greedy: true
  dagger_two_channels:
    label: "DAgger(horizon) + egocentric net, the paper's two channels (ours)"
    signal: imitation
    recipe: dagger_horizon
    records: two_channels
  dagger_ppo:
    label: "DAgger(horizon) + PPO fine-tuning, 1024 episodes (ours)"
    signal: imitation+reward
    recipe: dagger_ppo
    records: ppo
# The planner rows (keys of run.planners.PLANNERS), at their defaults: the paper's tuning.
planners: [oracle_sweep, sweep_carry_on, sweep, horizon4, horizon, handover, frontier,
  frontier_classic, myopic, random]
# The page's prose (str.format; rl_mapping.experiments.beyond fills it in from the table).
# `header` opens table.md: the meta's keys, `git` its first 12 characters, `train_minutes`
# the first row's training and `trained` whether it was trained here.
header: >-
  Every approach on the same {maps} test maps (Table 1's, eval.seed {test_seed}) and {maps}
  validation maps (eval.seed {validation_seed}), device {device}, git {git}, {date}. Every
  learned row: {seeds} training seeds, sampling from π (greedy beside some). **Selected on the
  test maps:** these recipes (DART, 5 students, noise 0.1, the channels) were chosen on eval.seed
  0 before the validation protocol; the validation column is the re-check. The first two rows
  add a search to the third's agents (`policy.search_weight`, `policy.horizon`; the first also
  re-times it: `policy.search_weight_final`, `policy.pull=richest`, `policy.truncate`), every
  setting chosen on the validation maps (results/beyond/trials.md); their training is the third
  row's, {train_minutes:.1f} min in all ({trained}). The fourth row fine-tunes the third's
  students towards the second row's search and acts without it (expert iteration,
  conf/experiment/dart_search.yaml: its settings chosen on the validation maps; its training
  includes the students').
# `summary` is README's paragraph (summary.md): the rows by name (`alone`, `plain`, `timed`,
# `expert`; `hand` the best planner), the two searches, what each buys (`gain`), the timed
# row's seed means (`seeds`) and its gaps to the best planner (`test_gap`, `valid_gap`).
summary: >-
  Beyond both: five DART students of the carry-on sweep, acting as one, score
  {alone[mean]:.1f} on Table 1's maps ({alone[validation_mean]:.1f} on validation maps). A
  horizon-{plain_search.horizon} search on their logits
  (`policy.search_weight={plain_search.search_weight:g}`, chosen on validation) adds
  {gain[plain][test][mean]:+.1f}: {plain[mean]:.1f} and {plain[validation_mean]:.1f}, against
  the sweep's {hand[mean]:.1f} and {hand[validation_mean]:.1f}. That search front-loads: it
  runs ahead of the sweep mid-episode and spends its lead in the last 50 steps, flying over
  ground it has read (results/beyond/trials.md). Re-timed (its weight from
  {timed_search.search_weight:g} at the first step to {timed_search.search_weight_final:g} at
  the last, its pull towards the richest unread window, the last steps planning only the moves
  left; chosen on validation), the same students score {timed[mean]:.1f} and
  {timed[validation_mean]:.1f} (seeds {seeds}), {test_gap:+.1f} and {valid_gap:+.1f} from the
  sweep. Fine-tuned towards the plain search (expert iteration, `+experiment=dart_search`), the
  five score {expert[mean]:.1f} and {expert[validation_mean]:.1f} with no search at all (`make
  reproduce-table PROFILE=beyond`; [docs/findings.md](docs/findings.md)).
