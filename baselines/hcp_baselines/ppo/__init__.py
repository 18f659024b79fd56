"""PPO (SEED Alg. 2, Table 4) and its hardware-conditioned variants."""
