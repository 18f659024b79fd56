"""Pieces the baselines share: networks, the HER replay buffer, observation flattening."""
