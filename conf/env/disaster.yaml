# The paper's Disaster Mapping environment (SPEC.md). Schema: rl_mapping.config.EnvConfig.
size: 25
map: bernoulli
prior: 0.1
sensor: local
sensor_radius: 1
sensor_accuracy: 0.8
episode_length: 300
num_actions: 4
