"""The tables, each a profile read from its spec in conf/table/: Table 1 (`reproduce`), the rl,
settings and beyond tables (`reward`, `settings`, `beyond`), ablations and several drones
(`multiagent`); a recipe's seeds against the planners (`study`), the pages (`tables`,
`figures`, `claims`). The top layer: it may import any other (runs, caches, recipes and
checks are the run layer's, rl_mapping/run/).
"""
