"""`cached_text`: computed once, read back by later processes, skipped when off or unwritable."""

from hcp_bench.disk_cache import cache_dir, cached_text


def _counting(text):
    calls = []

    def compute():
        calls.append(1)
        return text

    return compute, calls


def test_text_is_computed_once_and_then_read_from_disk(tmp_path, monkeypatch):
    monkeypatch.setenv("HCP_BENCH_CACHE", str(tmp_path))
    compute, calls = _counting("<robot/>")
    assert cached_text("urdf", "key", compute) == "<robot/>"
    assert cached_text("urdf", "key", compute) == "<robot/>"
    assert len(calls) == 1
    (entry,) = (tmp_path / "urdf").iterdir()
    assert entry.read_text() == "<robot/>"
    other, other_calls = _counting("<other/>")
    assert cached_text("urdf", "another key", other) == "<other/>" and len(other_calls) == 1


def test_off_computes_every_time_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("HCP_BENCH_CACHE", "off")
    monkeypatch.chdir(tmp_path)
    compute, calls = _counting("x")
    assert cache_dir() is None
    cached_text("urdf", "key", compute)
    cached_text("urdf", "key", compute)
    assert len(calls) == 2 and list(tmp_path.iterdir()) == []


def test_an_unwritable_cache_is_skipped(tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setenv("HCP_BENCH_CACHE", str(blocker / "cache"))  # a folder inside a file
    compute, calls = _counting("x")
    assert cached_text("urdf", "key", compute) == "x"
    assert cached_text("urdf", "key", compute) == "x" and len(calls) == 2


def test_the_default_follows_xdg(tmp_path, monkeypatch):
    monkeypatch.delenv("HCP_BENCH_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache_dir() == tmp_path / "hcp_bench"


def test_an_empty_setting_means_the_default(tmp_path, monkeypatch):
    monkeypatch.setenv("HCP_BENCH_CACHE", "")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache_dir() == tmp_path / "hcp_bench"
