"""DDPG with HER (reference section 4), and the conditioning variants as configurations of it."""

from hcp_baselines.ddpg_her.algorithm import DdpgHer, DdpgHerConfig

__all__ = ["DdpgHer", "DdpgHerConfig"]
