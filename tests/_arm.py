"""Helpers of the ARM firmware tests: the toolchain is required in CI and skipped elsewhere."""

from __future__ import annotations

import os
import shutil

import pytest


def require_tools(*names: str) -> None:
    """Skip when a tool is missing on a developer's machine; fail in CI (``CI=true``),
    where ``.ci/run`` installs the toolchain first."""
    missing = [n for n in names if shutil.which(n) is None]
    if not missing:
        return
    msg = f"not installed: {', '.join(missing)} (.ci/run installs them)"
    if os.environ.get("CI"):
        pytest.fail(msg)
    pytest.skip(msg)
