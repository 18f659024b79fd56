import json
import subprocess
import sys

import pytest

from hcp_bench.cli import main
from hcp_bench.encoding import ENCODING_KINDS


def test_sample_writes_urdf_and_json(tmp_path, capsys):
    assert main(["robots", "sample", "--type", "E", "--count", "3", "--seed", "0", "--out", str(tmp_path)]) == 0
    names = sorted(path.name for path in tmp_path.iterdir())
    assert names == sorted(f"E-s0-000{i}.{ext}" for i in range(3) for ext in ("json", "urdf"))
    spec = json.loads((tmp_path / "E-s0-0000.json").read_text())
    assert spec["robot_type"] == "E" and len(spec["damping"]) == 6
    urdf = (tmp_path / "E-s0-0000.urdf").read_text()
    assert "<robot" in urdf and "<dynamics" in urdf and "_rotor" not in urdf  # the portable URDF


def test_sample_writes_mjcf(tmp_path, capsys):
    mujoco = pytest.importorskip("mujoco")
    argv = ["robots", "sample", "--type", "E", "--count", "1", "--out", str(tmp_path), "--format", "mjcf"]
    assert main(argv) == 0
    assert sorted(path.name for path in tmp_path.iterdir()) == ["E-s0-0000.json", "E-s0-0000.xml"]
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "E-s0-0000.xml"))
    assert model.njnt == model.nu == 6 and model.site("poi").id >= 0


@pytest.mark.parametrize("kind", ENCODING_KINDS)  # the parser's choices are written out: each must be there
def test_encode_a_spec(tmp_path, capsys, kind):
    dim = {"kinematic": 48, "kinematic_world": 48, "dynamics": 28, "lengths": 10, "random": 28}[kind]
    main(["robots", "sample", "--type", "I", "--out", str(tmp_path)])
    capsys.readouterr()
    assert main(["robots", "encode", str(tmp_path / "I-s0-0000.json"), "--kind", kind]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["kind"] == kind and result["dim"] == dim == len(result["vector"])


def test_encode_a_urdf_equals_encoding_its_spec(tmp_path, capsys):
    main(["robots", "sample", "--type", "G", "--out", str(tmp_path)])
    capsys.readouterr()
    main(["robots", "encode", str(tmp_path / "G-s0-0000.json")])
    from_spec = json.loads(capsys.readouterr().out)["vector"]
    main(["robots", "encode", str(tmp_path / "G-s0-0000.urdf"), "--ee-link", "poi"])
    from_urdf = json.loads(capsys.readouterr().out)["vector"]
    assert from_spec == pytest.approx(from_urdf, abs=1e-12)


def test_show_writes_a_picture(tmp_path):
    from PIL import Image

    out = tmp_path / "robot.png"
    assert main(["robots", "show", "--type", "I", "--index", "0", "--out", str(out)]) == 0
    image = Image.open(out)
    assert image.size == (480, 360)
    assert len(set(image.convert("RGB").tobytes())) > 10  # something was drawn


@pytest.mark.parametrize(
    "out, message",
    [
        ("robot.txt", "name an image file"),
        ("robot.psd", "name an image file"),  # PIL reads it, but cannot write it
        ("missing/robot.png", "no directory"),
    ],
)
def test_show_refuses_an_out_it_cannot_write_as_asked(tmp_path, capsys, out, message):
    assert main(["robots", "show", "--out", str(tmp_path / out)]) == 2
    assert message in capsys.readouterr().err and not (tmp_path / "missing").exists()


def test_show_grid_hands_the_tool_to_the_grid(tmp_path, monkeypatch):
    """`--grid --tool peg` draws the grid with pegs (tests/sim/test_render.py checks the pegs)."""
    import numpy as np

    from hcp_bench.sim import render

    drawn = []

    def grid(specs, tool):
        drawn.append((len(specs), tool))
        return np.zeros((8, 8, 3), dtype=np.uint8)

    monkeypatch.setattr(render, "render_grid", grid)
    assert main(["robots", "show", "--grid", "--tool", "peg", "--out", str(tmp_path / "grid.png")]) == 0
    assert drawn == [(12, "peg")] and (tmp_path / "grid.png").is_file()


def test_splits_list_and_show(capsys):
    assert main(["splits", "list"]) == 0
    assert "reacher-E" in capsys.readouterr().out
    assert main(["splits", "show", "reacher-E"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert shown["held_out"] == ["E"] and shown["pool_sizes"]["test:E"] == 1000


def test_bank_verify(capsys):
    assert main(["bank", "verify"]) == 0
    assert "OK" in capsys.readouterr().out


def test_bank_generate_refuses_to_overwrite_the_frozen_bank(capsys):
    assert main(["bank", "generate"]) == 2
    assert "frozen" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv,message",
    [
        (["splits", "show", "reacher-Q"], "unknown split 'reacher-Q'"),
        (["robots", "encode", "/no/such/file.json"], "no such file"),
        (["robots", "show", "--type", "E", "--index", "5000", "--out", "x.png"], "--index 5000"),
    ],
)
def test_user_errors_are_one_line_and_exit_2(argv, message):
    result = subprocess.run([sys.executable, "-m", "hcp_bench", *argv], capture_output=True, text=True)
    assert result.returncode == 2
    assert message in result.stderr
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "urdf, reason",
    [
        (
            '<robot name="x"><link name="a"/><joint name="j" type="revolute">'
            '<parent link="a"/><child link="b"/></joint></robot>',
            "Joint [j] is of type REVOLUTE but it does not specify limits",
        ),
        ("<robot", "XML_ERROR_PARSING_ELEMENT"),
    ],
)
def test_a_bad_urdf_is_one_line_with_urdfdoms_reason(tmp_path, urdf, reason):
    """urdfdom prints its reasons from C++ straight to stderr; the user reads one line with the first."""
    path = tmp_path / "bad.urdf"
    path.write_text(urdf)
    result = subprocess.run(
        [sys.executable, "-m", "hcp_bench", "robots", "encode", str(path)], capture_output=True, text=True
    )
    assert result.returncode == 2
    [line] = result.stderr.strip().splitlines()
    assert line.startswith("hcp-bench: error: not a valid URDF: ") and reason in line


def test_unknown_type_is_rejected_by_the_parser():
    result = subprocess.run(
        [sys.executable, "-m", "hcp_bench", "robots", "sample", "--type", "Z", "--out", "x"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "invalid choice: 'Z'" in result.stderr and "Traceback" not in result.stderr


def test_bad_spec_file_is_a_user_error(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"robot_id": "x"}))
    result = subprocess.run(
        [sys.executable, "-m", "hcp_bench", "robots", "encode", str(bad)], capture_output=True, text=True
    )
    assert result.returncode == 2 and "missing fields" in result.stderr


def test_a_library_error_keeps_its_traceback(tmp_path, monkeypatch):
    """Only errors about the user's input are one line; a ValueError from a bug propagates."""
    from hcp_bench.robots import export

    def broken(*args, **kwargs):
        raise ValueError("a bug in the library")

    monkeypatch.setattr(export, "export_robot", broken)
    with pytest.raises(ValueError, match="a bug in the library"):
        main(["robots", "sample", "--type", "E", "--out", str(tmp_path)])


def test_a_file_exists_error_from_inside_a_run_keeps_its_traceback(tmp_path, monkeypatch):
    """`run` reports the run directory's own refusals (a run already there, another process
    running it) in one line; a FileExistsError from anywhere else in training is a bug: before,
    `run` turned every one into exit 2."""
    from hcp_bench.algorithms import get_algorithm

    def broken(self, budget, callback=None):
        raise FileExistsError("a bug in the library")

    monkeypatch.setattr(get_algorithm("ddpg-her"), "train", broken)
    argv = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "1", "--out", str(tmp_path)]
    with pytest.raises(FileExistsError, match="a bug in the library"):
        main(argv)


def test_a_bad_count_is_a_user_error(tmp_path, capsys):
    assert main(["robots", "sample", "--type", "E", "--count", "-1", "--out", str(tmp_path)]) == 2
    assert "count" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["run", "--algo", "hcp-e", "--episodes", "1", "--steps", "2"], "not allowed with argument --episodes"),
        (["run", "--algo", "hcp-e", "--seed", "-1"], "expected a seed of 0 or more, got '-1'"),
        (["eval", "--algo", "oracle", "--split", "reacher-E", "--seed", "-5"], "expected a seed of 0 or more"),
        (["plot", "curvs", "--out", "x.png"], "invalid choice: 'curvs'"),
    ],
)
def test_a_command_line_argparse_refuses_is_one_line_too(argv, message):
    result = subprocess.run([sys.executable, "-m", "hcp_bench", *argv], capture_output=True, text=True)
    assert result.returncode == 2
    assert message in result.stderr and "(see hcp-bench" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_an_output_path_that_is_a_file_is_one_line(tmp_path, capsys):
    occupied = tmp_path / "a-file"
    occupied.write_text("")
    argv = ["run", "--algo", "zero-action", "--split", "reacher-E", "--episodes", "1", "--out", str(occupied)]
    assert main(argv) == 2
    assert f"--out {occupied} is a file: name the folder" in capsys.readouterr().err
    under = occupied / "runs"  # a folder below a file: what the system says of it
    assert main([*argv[:-1], str(under)]) == 2
    assert f"{under / 'zero-action-reacher-E-seed0'}: Not a directory" in capsys.readouterr().err


def test_sample_refuses_no_robots_and_encode_names_a_broken_spec(tmp_path, capsys):
    assert main(["robots", "sample", "--type", "E", "--count", "0", "--out", str(tmp_path / "none")]) == 2
    assert "--count 0: expected 1 or more robots" in capsys.readouterr().err
    assert not (tmp_path / "none").exists()
    spec = tmp_path / "broken.json"
    spec.write_text("{cut off")
    assert main(["robots", "encode", str(spec)]) == 2
    assert f"{spec}: Expecting property name" in capsys.readouterr().err


def test_a_validation_larger_than_its_pool_is_refused_before_anything_is_written(tmp_path, capsys):
    argv = ["run", "--algo", "ppo", "--split", "hopper", "--val-robots", "101", "--out", str(tmp_path / "runs")]
    assert main(argv) == 2  # the hopper's val pool holds 100: a robot would count twice in one score
    assert "pool val of split hopper holds 100 robots: a trial of 101 would repeat some" in capsys.readouterr().err
    assert not (tmp_path / "runs").exists()


def test_an_algorithm_in_the_wrong_case_is_pointed_to_its_name(capsys):
    assert main(["run", "--algo", "HCP-E", "--split", "reacher-E"]) == 2
    assert "no algorithm 'HCP-E'; did you mean hcp-e" in capsys.readouterr().err


def test_plot_names_an_unknown_split(tmp_path, capsys):
    argv = ["plot", "curves", "--split", "reacher-q", "--runs", str(tmp_path), "--out", str(tmp_path / "c.png")]
    assert main(argv) == 2
    assert "unknown split 'reacher-q'; did you mean reacher-" in capsys.readouterr().err


def test_a_split_name_is_taken_in_either_case(tmp_path, capsys):
    argv = ["eval", "--algo", "zero-action", "--split", "Reacher-e", "--pool", "test:e", "--trials", "1"]
    assert main([*argv, "--robots", "1", "--json"]) == 0
    (result,) = json.loads(capsys.readouterr().out)["results"]
    assert (result["split"], result["pool"]) == ("reacher-E", "test:E")
    assert main(["splits", "show", "HOPPER"]) == 0 and '"name": "hopper"' in capsys.readouterr().out
    argv = ["sweep", "--algos", "zero-action", "--splits", "reacher-e", "--seeds", "0", "--out", str(tmp_path)]
    assert main([*argv, "--boards", str(tmp_path / "boards")]) == 0  # smoke: 1 trial x 2 robots
    assert (tmp_path / "zero-action-reacher-E-seed0" / "evaluation.json").is_file()  # named as the split is


def test_output_into_a_closed_pipe_ends_quietly():
    """`hcp-bench ... | head`: the reader goes away; before, two BrokenPipeError tracebacks."""
    import os
    import subprocess
    import sys

    environment = {key: value for key, value in os.environ.items() if key != "PYTHONUNBUFFERED"}  # buffered, as usual
    process = subprocess.Popen(
        [sys.executable, "-m", "hcp_bench", "splits", "list"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=environment,
    )
    process.stdout.close()  # before it writes: its first line meets a closed pipe
    _, error = process.communicate(timeout=120)
    assert process.returncode == 1 and b"Traceback" not in error and b"BrokenPipe" not in error


@pytest.mark.parametrize("quiet, terminal, bar", [(False, True, True), (True, True, False), (False, False, False)])
def test_a_bar_only_on_a_terminal_and_plain_lines_with_quiet_or_elsewhere(quiet, terminal, bar, monkeypatch):
    import argparse

    from hcp_bench.cli import _show_bar

    monkeypatch.setattr(sys.stdout, "isatty", lambda: terminal)
    assert _show_bar(argparse.Namespace(quiet=quiet)) is bar
