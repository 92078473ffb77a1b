"""The run layer: the front door of every `train.py` and `evaluate.py` call (cli: early refusals,
override checks, exit codes; runs: train-then-evaluate, threads), between learners/ and
experiments/."""
