"""ada-ground as a user installs it: a wheel in a fresh venv, run outside the source tree.

Catches what an editable install hides: files that are not shipped (the plans, the
firmware sources), paths computed from the source tree, missing dependencies.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SKIP = (".git", ".venv", "build", "dist", "demo-out", "__pycache__", "*.egg-info", ".pytest_cache",
        ".ruff_cache", ".hypothesis")


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout_s: float
         ) -> subprocess.CompletedProcess[str]:
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout_s)
    assert done.returncode == 0, f"{' '.join(cmd)}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_wheel_installed_outside_the_tree_runs_the_demo(tmp_path: Path) -> None:
    src = tmp_path / "src"  # build from a copy, so the checkout gets no build/ folder
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(*SKIP))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp_path / "dist"),
          str(src)], tmp_path, env, 300)
    wheel = next((tmp_path / "dist").glob("ada_ground-*.whl"))
    home = tmp_path / "venv"
    venv.create(home, with_pip=True)
    py, exe = home / "bin" / "python", home / "bin" / "ada-ground"
    _run([str(py), "-m", "pip", "install", "-q", str(wheel)], tmp_path, env, 600)
    work = tmp_path / "elsewhere"
    work.mkdir()
    run = _run([str(exe), "sim", "run", "--plan", "hold", "--trials", "1", "--out", "runs"],
               work, env, 300)
    assert "1 log folder in runs" in run.stdout
    assert (work / "runs" / "trial-000" / "meta.json").is_file()
    demo = _run([str(exe), "demo", "--out", "demo"], work, env, 600)
    assert (work / "demo" / "report" / "report.html").is_file(), demo.stdout[-2000:]
    assert (work / "demo" / "report" / "metrics.json").is_file()
