"""Output that C++ writes to file descriptor 2 is caught, and stderr works again afterwards."""

import os

from hcp_bench.native_output import captured_stderr


def test_what_is_written_to_descriptor_2_is_captured_and_then_restored(capfd):
    with captured_stderr() as lines:
        os.write(2, b"Error:   from C++\n\n   at line 7\n")
    assert lines == ["Error:   from C++", "at line 7"]
    os.write(2, b"after\n")
    assert capfd.readouterr().err == "after\n"


def test_the_descriptor_is_restored_when_the_block_raises(capfd):
    try:
        with captured_stderr() as lines:
            os.write(2, b"before the error\n")
            raise RuntimeError("boom")
    except RuntimeError:
        pass
    assert lines == ["before the error"]
    os.write(2, b"after\n")
    assert capfd.readouterr().err == "after\n"
