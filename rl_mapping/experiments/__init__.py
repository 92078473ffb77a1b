"""The tables, each a profile read from its spec in conf/table/: Table 1 (`reproduce`), the rl
and settings tables (`learned`), the beyond table (`beyond`), ablations and several drones
(`multiagent`); a recipe's seeds against the planners (`study`), the learned rows' columns and
Table 1's page (`tables`). The top layer: it may import any other (runs, caches, recipes and
checks such as claims are the run layer's, rl_mapping/run/; the figures are drawn in
rl_mapping/figures.py, the markdown in rl_mapping/pages.py).
"""
