# The paper's A2C (rl_mapping.a2c); its settings are the train group's.
name: a2c
