"""`atomic_path`: a file is replaced whole or not at all."""

import signal

import pytest

from hcp_bench.files import atomic_path, remove_stale_temporaries


def test_the_file_appears_whole_when_the_block_ends(tmp_path):
    path = tmp_path / "deep" / "run.json"
    with atomic_path(path) as temporary:
        temporary.write_text("new")
        assert not path.exists()
    assert path.read_text() == "new" and list(path.parent.iterdir()) == [path]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "run.json"
    path.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(path) as temporary:
            temporary.write_text("half")
            raise RuntimeError("interrupted")
    assert path.read_text() == "old" and list(tmp_path.iterdir()) == [path]


def test_a_long_name_is_cut_in_the_temporary_so_the_write_stays_within_the_limit(tmp_path):
    path = tmp_path / ("r" * 240 + ".json")  # 245 characters: a temporary with the whole name would pass 255
    with atomic_path(path) as temporary:
        assert len(temporary.name) < 60
        temporary.write_text("new")
    assert path.read_text() == "new"


def killed_mid_write(path):
    """Writes half of `path` through `atomic_path` in a process killed (SIGKILL) inside the
    block, as a run killed while it saves a checkpoint; the files it left beside `path`."""
    import subprocess
    import sys

    before = set(path.parent.iterdir()) if path.parent.exists() else set()
    script = (
        "import os, signal, sys\n"
        "from hcp_bench.files import atomic_path\n"
        "with atomic_path(sys.argv[1]) as temporary:\n"
        "    temporary.write_bytes(b'half')\n"
        "    os.kill(os.getpid(), signal.SIGKILL)\n"
    )
    finished = subprocess.run([sys.executable, "-c", script, str(path)])
    assert finished.returncode == -9
    return sorted(set(path.parent.iterdir()) - before)


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="no SIGKILL on this system")
def test_a_write_killed_mid_block_leaves_a_temporary_that_names_its_file_and_is_removed_later(tmp_path):
    path = tmp_path / "checkpoint.pt"
    path.write_bytes(b"old")
    (left,) = killed_mid_write(path)
    assert left.name.startswith(".checkpoint.pt.") and left.read_bytes() == b"half" and path.read_bytes() == b"old"
    (tmp_path / "notes.tmp").write_text("the user's")  # not atomic_path's: kept
    (tmp_path / ".notes.tmp").write_text("the user's, hidden")
    (tmp_path / "tested").mkdir()
    (below,) = killed_mid_write(tmp_path / "tested" / "test-E.json")  # another folder's: kept
    assert remove_stale_temporaries(tmp_path) == [left]
    assert sorted(p.name for p in tmp_path.iterdir()) == [".notes.tmp", "checkpoint.pt", "notes.tmp", "tested"]
    assert below.exists()


def test_with_an_age_only_temporaries_left_that_long_ago_are_removed(tmp_path):
    import os
    import time

    (old,) = killed_mid_write(tmp_path / "a.json")
    (recent,) = killed_mid_write(tmp_path / "b.json")
    os.utime(old, (time.time() - 7200, time.time() - 7200))
    assert remove_stale_temporaries(tmp_path, older_than=3600) == [old]
    assert recent.exists()


def test_the_new_file_reaches_the_disk_before_it_replaces_the_old_and_the_rename_after(tmp_path, monkeypatch):
    """So that a machine going down mid-run leaves the old file or the new one, not an empty
    one (a rename can reach the disk before the data it names)."""
    import os

    from hcp_bench import files

    if not os.path.isdir("/proc/self/fd"):
        pytest.skip("names a file handle through /proc")
    events = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(handle):
        target = os.readlink(f"/proc/self/fd/{handle}")
        if os.path.isdir(target):
            events.append(("sync", "the file's folder" if os.path.samefile(target, tmp_path) else target))
        else:
            with open(target) as stream:
                events.append(("sync", stream.read()))
        real_fsync(handle)

    def replace(source, destination):
        events.append(("replace", os.path.basename(destination)))
        real_replace(source, destination)

    monkeypatch.setattr(files.os, "fsync", fsync)
    monkeypatch.setattr(files.os, "replace", replace)
    path = tmp_path / "run.json"
    with atomic_path(path) as temporary:
        temporary.write_text("new")
    assert events == [("sync", "new"), ("replace", "run.json"), ("sync", "the file's folder")]
    assert path.read_text() == "new"


def test_a_file_system_that_cannot_sync_still_gets_the_file_whole(tmp_path, monkeypatch):
    import os

    from hcp_bench import files

    def cannot(handle):
        raise OSError("fsync is not supported here")

    monkeypatch.setattr(files.os, "fsync", cannot)
    path = tmp_path / "run.json"
    with atomic_path(path) as temporary:
        temporary.write_text("new")
    assert path.read_text() == "new" and list(tmp_path.iterdir()) == [path]
    assert os.stat(path).st_mode & 0o777 == 0o666 & ~_umask()


def _umask():
    import os

    mask = os.umask(0)
    os.umask(mask)
    return mask
