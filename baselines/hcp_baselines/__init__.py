"""hcp-bench baselines (DDPG+HER, PPO and the HCP family); registered through entry points."""
