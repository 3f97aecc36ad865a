"""The test session's table cache: never the user's.

The links' tables and equilibria are kept on disk (:mod:`bistable_robot.util.disk_cache`); the tests,
their xdist workers and the CLI subprocesses they start keep theirs in pytest's own cache folder
(``.pytest_cache/d/bistable-robot``), so a test run neither reads nor fills ``~/.cache`` and a
second run finds its tables built (they are keyed by the code that computes them). Tests of the
cache itself point ``BISTABLE_ROBOT_CACHE`` at their ``tmp_path``.
"""

import os
import tempfile

CACHE_ENV = "BISTABLE_ROBOT_CACHE"
"""bistable_robot.util.disk_cache.CACHE_ENV, named here without importing the package: importing it
picks MuJoCo's GL backend, which the GL tests want to see happen themselves."""
CALLBACK_ENV = "BISTABLE_ROBOT_CALLBACK"
"""bistable_robot.model.scenes.CALLBACK_ENV, for the same reason."""


def pytest_configure(config):
    cache = getattr(config, "cache", None)  # None under -p no:cacheprovider
    folder = (
        cache.mkdir("bistable-robot") if cache is not None else tempfile.mkdtemp(prefix="bistable-robot-")
    )
    os.environ[CACHE_ENV] = str(folder)
    # The suite tests the Python callback, the reference, and asks for the compiled law by name.
    os.environ.pop(CALLBACK_ENV, None)
