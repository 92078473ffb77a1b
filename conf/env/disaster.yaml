# The paper's Disaster Mapping environment (SPEC.md). Schema: rl_mapping.config.EnvConfig.
size: 25
map: bernoulli
prior: 0.1
sensor: local
sensor_radius: 1
sensor_accuracy: 0.8
sensor_range: 5  # range sensor only
sensor_fov: 90.0  # range sensor only, degrees
episode_length: 300
num_actions: 4  # 6 adds turning left/right by 30 degrees (needed by env.sensor=range)
num_agents: 1
