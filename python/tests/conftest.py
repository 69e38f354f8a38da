"""Shared fixtures: the repository's reference logs and the tcpcal CLI to compare with."""

import json
import os
import pathlib
import subprocess

import pytest

PYTHON_DIR = pathlib.Path(__file__).resolve().parent.parent
REPO = PYTHON_DIR.parent
DATA = REPO / "tests" / "data"

REFERENCE_LOGS = [
    "paper-table1-exact",
    "three-styli-noisy-abc",
    "two-styli-noisy-quaternion",
    "one-stylus-noisy-rpy",
    "one-stylus-exact-rotvec",
]


def cli_path() -> pathlib.Path:
    """The CLI built from the same sources (run-tests.sh builds it; TCPCAL_CLI overrides)."""
    if "TCPCAL_CLI" in os.environ:
        return pathlib.Path(os.environ["TCPCAL_CLI"])
    for candidate in (PYTHON_DIR / "target" / "release" / "tcpcal", REPO / "target" / "release" / "tcpcal"):
        if candidate.exists():
            return candidate
    pytest.fail("no tcpcal CLI: set TCPCAL_CLI or run python/run-tests.sh, which builds it")


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI from the repository root: cli(args) -> CompletedProcess; cli.json(args) -> parsed stdout."""
    path = cli_path()

    class Cli:
        def run(self, *args, check=True):
            done = subprocess.run([str(path), *map(str, args)], cwd=REPO, capture_output=True, text=True)
            if check and done.returncode != 0:
                raise AssertionError(f"tcpcal {' '.join(map(str, args))} exited {done.returncode}: {done.stderr}")
            return done

        def json(self, *args):
            return json.loads(self.run(*args).stdout)

    return Cli()


@pytest.fixture()
def in_repo(monkeypatch):
    """Run in the repository root, so that relative paths (and the JSON's `source`) match the CLI's."""
    monkeypatch.chdir(REPO)
    return REPO
