from rl_mapping.compose import register_schemas

register_schemas()  # the tests compose conf/ as train.py and evaluate.py do
