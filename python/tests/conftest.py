"""Shared fixtures: the repository root and the CLI binary the bindings are compared with.

The binary is $TOWED_TMA_BIN, else the repository's target/release/towed-tma (which
`cargo test --release` builds before .ci/run runs these tests)."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def cli():
    exe = pathlib.Path(os.environ.get("TOWED_TMA_BIN", ROOT / "target" / "release" / "towed-tma"))
    if not exe.is_file():
        pytest.fail(f"no towed-tma binary at {exe}: run `cargo build --release` or set TOWED_TMA_BIN")

    def run(*args, cwd=None):
        p = subprocess.run([str(exe), *map(str, args)], capture_output=True, cwd=cwd)
        assert p.returncode == 0, p.stderr.decode()
        return p.stdout

    return run
