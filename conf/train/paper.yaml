# The paper's Training Details: every default of rl_mapping.config.TrainConfig (one env,
# 20-step rollouts, lr 1e-4 halved every 5k episodes, 10k episodes, gamma 0.99, clip 50,
# entropy 0.001: 150,000 updates of 20 samples).
