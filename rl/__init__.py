"""Deep reinforcement learning on the hut_mj suites: CACER, DDPG and D3QN, training,
checkpoints and evaluation."""
