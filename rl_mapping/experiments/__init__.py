"""Whole runs and the tables built from them: train-then-evaluate (`runs`), the run cache,
Table 1 (`reproduce`) and every profile's table (beyond, rl, settings, ablations,
multiagent), figures, shipping agents to models/, and the recipes read from
conf/experiment/ (`recipes`). The top layer: it may import any other.
"""
