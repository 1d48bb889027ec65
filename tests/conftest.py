"""Shared test set-up: no test signs with the developer's own key by accident, and
Ctrl-C reaches the commands the tests interrupt."""

from __future__ import annotations

import signal

import pytest

# A suite started in the background of a non-interactive shell (`make test &`, nohup, some
# CI runners) inherits SIGINT ignored, and an ignored signal stays ignored across exec: the
# commands the tests interrupt with SIGINT or a typed ^C would never see it. A handled
# signal is reset to the default on exec, so handling it here gives every child the
# terminal's behaviour.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(autouse=True)
def _no_user_signing_key(tmp_path_factory, monkeypatch):
    """Point the default key path (``$XDG_CONFIG_HOME/ada-ground/signing.key``) at an
    empty folder and drop ``ADA_KEY``: a key generated on this machine would make every
    port command sign, and an unkeyed simulated agent's answers would be refused."""
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path_factory.mktemp("config")))
    # and `sim serve`'s default flash files go to a folder of the test's own
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path_factory.mktemp("state")))
    monkeypatch.delenv("ADA_KEY", raising=False)


@pytest.fixture(params=("python", "sitl"))
def firmware(request) -> str:
    """The agent a ground-station test runs against: the Python simulated agent, or ADA's
    firmware core built for the host in lockstep with the same simulator (docs/firmware.md)."""
    return request.param
