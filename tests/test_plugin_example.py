"""The example plug-in (`examples/plugin_sb3`): a separate package registers `sb3-sac-her`, and
hcp-bench trains it through its command line without any change to hcp-bench.

CI installs it (`pip install -e examples/plugin_sb3`, the README's test command); where its
distribution is not installed, the tests that need it are skipped. Installed but not
registered (an entry point renamed) fails.
"""

import csv
import importlib.metadata
import json
import subprocess
import sys

import gymnasium
import numpy as np
import pytest

from hcp_bench.algorithms import get_algorithm, registrations
from hcp_bench.runner.train import training_env_factory


def _installed() -> bool:
    try:
        importlib.metadata.distribution("hcp-sb3-plugin")
    except importlib.metadata.PackageNotFoundError:
        return False
    return True


pytestmark = pytest.mark.skipif(
    not _installed(), reason="the example plug-in is not installed (pip install -e examples/plugin_sb3)"
)


def test_the_plugin_is_registered_by_its_own_distribution():
    registration = registrations()["sb3-sac-her"]
    assert registration.distribution == "hcp-sb3-plugin"
    assert get_algorithm("sb3-sac-her").hardware == "kinematic"


def test_hcp_bench_trains_the_plugin_through_its_command_line(tmp_path):
    command = [sys.executable, "-m", "hcp_bench", "run", "--algo", "sb3-sac-her", "--split", "reacher-E"]
    result = subprocess.run([*command, "--steps", "450", "--out", str(tmp_path)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    checkpoint = tmp_path / "sb3-sac-her-reacher-E-seed0" / "checkpoint.pt"
    plugin = get_algorithm("sb3-sac-her")
    factory = training_env_factory(plugin, "reacher-E", "reacher")
    restored = plugin.load(checkpoint, factory)
    assert restored.model.num_timesteps == 450  # 50 gradient steps after the 400 of warm-up
    evaluation = json.loads((checkpoint.parent / "evaluation.json").read_text())  # it keeps no counters:
    assert (evaluation["steps"], evaluation["episodes"]) == (450, 2)  # the budget's, and its progress's
    with (checkpoint.parent / "progress.csv").open() as stream:
        assert [row["episodes"] for row in csv.DictReader(stream)][-1] == "2"
    env = factory(0)
    observation, _ = env.reset(seed=0)
    assert gymnasium.spaces.Box(-1, 1, (7,)).contains(restored.act(observation))
    env.close()
    from hcp_bench.algorithms import Budget

    updates = restored.model._n_updates  # the replay is not in the checkpoint: it fills again first
    restored.train(Budget(steps=5))  # HER raised here, sampling the empty buffer
    assert restored.model._n_updates == updates
    restored.train(Budget(steps=400))
    assert restored.model.num_timesteps == 855 and restored.model._n_updates == updates + 5


def test_the_plugin_reports_each_episode_and_stops_when_told():
    from hcp_bench.algorithms import Budget

    plugin = get_algorithm("sb3-sac-her")
    algorithm = plugin(plugin.preset("smoke"), training_env_factory(plugin, "reacher-E", "reacher"), seed=0)
    seen = []
    algorithm.train(Budget(episodes=2), callback=lambda progress: seen.append(progress))
    assert [(p.episodes, p.steps) for p in seen] == [(1, 200), (2, 400), (2, 400)]  # each episode, then the end
    assert all(0.0 <= p.metrics["success"] <= 1.0 for p in seen[:2])
    stopped = []
    algorithm.train(Budget(episodes=2), callback=lambda progress: stopped.append(progress) or True)
    assert stopped[0].steps == 600 and algorithm.model.num_timesteps == 600  # stopped after its first episode


def _with_payload(model_zip: bytes, payload) -> bytes:
    """An SB3 saved model whose serialised learning-rate schedule is `payload`, pickled."""
    import base64
    import io
    import zipfile

    import cloudpickle

    source, crafted = zipfile.ZipFile(io.BytesIO(model_zip)), io.BytesIO()
    with zipfile.ZipFile(crafted, "w") as target:
        for name in source.namelist():
            content = source.read(name)
            if name == "data":
                data = json.loads(content)
                data["lr_schedule"][":serialized:"] = base64.b64encode(cloudpickle.dumps(payload)).decode()
                content = json.dumps(data).encode()
            target.writestr(name, content)
    return crafted.getvalue()


class _TouchOnUnpickling:
    def __init__(self, path) -> None:
        self.path = path

    def __reduce__(self):
        import pathlib

        return (pathlib.Path.touch, (pathlib.Path(self.path),))


def test_a_checkpoint_whose_sb3_model_would_run_code_is_read_without_running_it(tmp_path):
    """SB3's `SAC.load` unpickles the zip's serialised entries, so a crafted checkpoint would
    run code on `run --resume` or `eval --run`; the plug-in takes only the zip's tensors and
    counters, and gets the same model back."""
    import io

    import torch
    from stable_baselines3 import SAC

    from hcp_bench.algorithms import Budget

    plugin = get_algorithm("sb3-sac-her")
    factory = training_env_factory(plugin, "reacher-E", "reacher")
    trained = plugin(plugin.preset("smoke"), factory, seed=0)
    trained.train(Budget(steps=450))  # 50 gradient steps: its tensors are not a fresh model's
    marker = tmp_path / "ran"
    crafted = _with_payload(trained.state_dict()["sb3_model_zip"].numpy().tobytes(), _TouchOnUnpickling(marker))
    with pytest.raises(Exception):  # noqa: B017, PT011 - whatever SB3 makes of the payload's None
        SAC.load(io.BytesIO(crafted))
    assert marker.exists()  # the payload is live
    marker.unlink()
    restored = plugin(plugin.preset("smoke"), factory, seed=1)
    restored.load_state_dict({"sb3_model_zip": torch.frombuffer(bytearray(crafted), dtype=torch.uint8)})
    assert not marker.exists()
    saved, loaded = trained.model.policy.state_dict(), restored.model.policy.state_dict()
    assert saved.keys() == loaded.keys() and all(torch.equal(saved[name], loaded[name]) for name in saved)
    assert torch.equal(trained.model.log_ent_coef, restored.model.log_ent_coef)
    for name in ("actor", "critic"):  # Adam's moments too, for a resumed run
        moments = getattr(trained.model, name).optimizer.state_dict()["state"]
        again = getattr(restored.model, name).optimizer.state_dict()["state"]
        assert moments.keys() == again.keys() and moments
        assert all(torch.equal(moments[i][key], again[i][key]) for i in moments for key in moments[i])
    assert (restored.model.num_timesteps, restored.model._n_updates) == (450, trained.model._n_updates) != (450, 0)
    env = factory(0)
    observation, _ = env.reset(seed=0)
    assert np.array_equal(restored.act(observation), trained.act(observation))
    env.close()
