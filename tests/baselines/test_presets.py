"""Every baseline's `paper` preset is the reference's table (section 4: SEED Table 3 for
DDPG+HER, Table 4 for PPO), written out here from the reference, not from the code; and `cpu`
differs from it in exactly the fields docs/algorithms.md lists. Before, only the difference
was tested, so a change to `paper` that `cpu` inherits passed."""

import dataclasses

import pytest

from hcp_bench.algorithms import get_algorithm, registrations

TABLE_3 = {  # reference section 4, DDPG+HER; and where it is silent, the authors' code as the docs say
    "actor_lr": 1e-4,
    "critic_lr": 1e-4,
    "critic_weight_decay": 1e-3,
    "decay_biases": False,  # HCP-E/mutils.py, add_weight_decay: biases spared
    "gamma": 0.99,
    "tau": 0.01,
    "batch_size": 128,
    "buffer_size": 1_000_000,
    "warmup_episodes": 50,
    "random_action": 0.1,
    "action_noise": 0.1,
    "gradient_steps": 100,
    "learn_during_warmup": False,  # HCP-E/ddpg.py: no steps until the warm-up is played
    "hidden": (128, 256, 256),
    "achieved_goal_input": False,  # the authors' input: joint state, goal, hardware vector
    "action_l2": 0.0,
    "torch_threads": 1,
    "overlap": False,
}
TABLE_4 = {  # reference section 4, PPO
    "actors": 8,
    "rollout_steps": 2048,
    "hidden": (128, 128),
    "lr": 1e-4,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "clip": 0.2,
    "minibatch": 512,
    "epochs": 5,
    "value_coef": 0.5,
    "entropy_coef": 0.015,
    "max_grad_norm": 1.0,
    "workers": 2,
    "torch_threads": 1,
}
EMBEDDING = {"embedding_dim": 32}  # v_h dim 32
DDPG_HER = ("ddpg-her", "hcp-e", "hcp-e-static", "ddpg-her-tool", "hcp-e-dyn", "ddpg-her-dyn", "ddpg-her-random")
DDPG_HER += ("hcp-i",)
PPO = ("ppo", "ppo-dyn", "hcp-i-ppo")

CPU_CHANGES = {  # docs/algorithms.md, "DDPG+HER presets" and "PPO presets"
    "ddpg-her": {
        "learn_during_warmup": True,
        "actor_lr": 1e-3,
        "critic_lr": 1e-3,
        "action_l2": 1.0,
        "decay_biases": True,
    },
    "ppo": {"rollout_steps": 256, "minibatch": 64, "epochs": 10, "lr": 3e-4, "entropy_coef": 0.0},
}


def _paper(name: str) -> dict:
    table = dict(TABLE_3 if name in DDPG_HER else TABLE_4)
    if name == "hcp-i":
        table |= EMBEDDING | {"embedding_lr": 1e-4}  # the vectors at the networks' step size
    if name == "hcp-i-ppo":
        table |= EMBEDDING
    return table


def test_every_baseline_of_ours_is_covered_here():
    ours = {name for name, registration in registrations().items() if registration.distribution == "hcp-bench"}
    assert ours - {"oracle", "zero-action", "random"} == set(DDPG_HER + PPO)


@pytest.mark.parametrize("name", DDPG_HER + PPO)
def test_paper_is_the_reference_table(name):
    assert dataclasses.asdict(get_algorithm(name).preset("paper")) == _paper(name)


@pytest.mark.parametrize("name", DDPG_HER + PPO)
def test_cpu_is_paper_with_the_documented_changes_only(name):
    paper = dataclasses.asdict(get_algorithm(name).preset("paper"))
    cpu = dataclasses.asdict(get_algorithm(name).preset("cpu"))
    changed = {field: value for field, value in cpu.items() if paper[field] != value}
    assert changed == CPU_CHANGES["ddpg-her" if name in DDPG_HER else "ppo"]
