"""Fixtures of the ispkit test suite: the repository and the command line.

The tests compare the package with the ``ispkit`` binary built from the
same sources: ``ISPKIT_CLI`` names it (``.ci/run`` sets it to
``target/release/ispkit``); without it, ``target/release/ispkit`` or
``target/debug/ispkit`` of the repository is used if built.
"""

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(scope="session")
def cli():
    given = os.environ.get("ISPKIT_CLI")
    candidates = [Path(given)] if given else [
        REPO / "target" / "release" / "ispkit",
        REPO / "target" / "debug" / "ispkit",
    ]
    for c in candidates:
        if c.is_file():
            return c
    pytest.fail(
        "no ispkit binary to compare with: build it (cargo build --release -p ispkit) "
        "or set ISPKIT_CLI"
    )


class Cli:
    def __init__(self, path):
        self.path = path

    def run(self, *args, check=True):
        """Runs the binary from the repository's root; returns the completed process."""
        p = subprocess.run(
            [str(self.path), "--quiet", *map(str, args)],
            cwd=REPO,
            capture_output=True,
            text=True,
        )
        if check and p.returncode != 0:
            raise AssertionError(f"ispkit {' '.join(map(str, args))} failed: {p.stderr}")
        return p

    def json(self, *args):
        return json.loads(self.run(*args).stdout)

    def error(self, *args):
        """The message of a command that fails on bad input (exit code 2): its
        standard error without `error: ` and the final newlines."""
        p = self.run(*args, check=False)
        assert p.returncode == 2, (p.returncode, p.stderr)
        assert p.stderr.startswith("error: ")
        return p.stderr[len("error: "):].rstrip("\n")


@pytest.fixture(scope="session")
def ispkit_cli(cli):
    return Cli(cli)


@pytest.fixture(autouse=True)
def _at_repo_root(monkeypatch):
    # Scenario paths in the tests are relative to the repository's root, as
    # the command line's are.
    monkeypatch.chdir(REPO)


def read_csv(path):
    """A CSV file with a header as a dict of float lists, each value read by
    Python's correctly rounded float()."""
    lines = Path(path).read_text().splitlines()
    names = lines[0].split(",")
    cols = {n: [] for n in names}
    for line in lines[1:]:
        for n, v in zip(names, line.split(",")):
            cols[n].append(float(v))
    return cols
