"""PyBullet, imported without its build-time banner on stderr (it would break one-line errors)."""

import os
import sys


def _import_quietly():
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no real stderr (embedded interpreters)
        import pybullet

        return pybullet
    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), 2)
        try:
            import pybullet
        finally:
            os.dup2(saved, 2)
            os.close(saved)
    return pybullet


pybullet = _import_quietly()
