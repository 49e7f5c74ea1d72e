"""The README's Python example runs as written (its first ```python block under
"## From Python"), in a fresh interpreter."""

import os
import re
import subprocess
import sys


def readme_example(root):
    text = (root / "README.md").read_text()
    section = text.split("\n## From Python\n", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_readme_example_runs(root, tmp_path):
    code = readme_example(root)
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, env=env, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "filter sensor    runs" in p.stdout
    assert re.search(r"^gsckf +cable +200 ", p.stdout, re.M), p.stdout
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "pip install matplotlib" in p.stdout
    else:
        assert (tmp_path / "study.png").stat().st_size > 0


def test_examples_run(root, tmp_path):
    ex = root / "python" / "examples"
    p = subprocess.run([sys.executable, str(ex / "shards_futures.py"), "--runs", "24",
                        "--shards", "3", "--out", str(tmp_path / "s"), "--check"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert "merged == unsharded: True" in p.stdout
    p = subprocess.run([sys.executable, str(ex / "byo_filter.py"), "--runs", "20"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert re.search(r"^filterpy +cable +20 ", p.stdout, re.M), p.stdout
