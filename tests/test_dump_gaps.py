"""A noisy serial capture with unrecoverable lines still gives a full replay of d̂."""

import numpy as np

from ada_ground.control.replay import replay
from analysis.dhat import replayed
from analysis.inputs import load_inputs
from firmware_protocol import textdump
from firmware_protocol.builds import FACTORY_2017, PUBLISHED_BUILD

N = 2560
T40 = np.arange(N) * 0.025


def test_inner_gap_is_interpolated_and_the_replay_covers_every_loop(tmp_path):
    z = 0.25 * (1 - np.exp(-T40 / 3.0)) + 0.01 * np.sin(2 * np.pi * 0.4 * T40)
    gamma = np.zeros(N)
    block = textdump.render_block(z, gamma).splitlines(keepends=True)
    lost = 1234  # one sample whose two copies disagree: the parser must not guess
    a, b = list(block), list(block)
    a[lost] = a[lost].replace(a[lost][:3], "9.9", 1)
    b[lost] = b[lost].replace(b[lost][:3], "7.7", 1)
    dump = tmp_path / "noisy.txt"
    dump.write_text("".join(a) + "".join(b), newline="")
    (trial,) = load_inputs([dump])
    assert len(trial.samples_40hz) == N - 1  # the disagreeing sample is dropped, not guessed
    params = {**PUBLISHED_BUILD, **FACTORY_2017}
    out = replayed(trial.samples_40hz, params, "ada-affl-2017")
    assert out is not None and len(out) == N  # every 25 ms loop, the gap interpolated
    z_printed = np.array([float(f"{v:f}") for v in z])  # what %f put on the wire
    exact = replay(T40, z_printed, params, personality="ada-affl-2017")["d_hat_n_s"].to_numpy()
    got = out["d_hat_n_s"].to_numpy()
    # before the gap the replay is the law itself; one interpolated 25 ms sample moves
    # the adapted d_hat (an integrator) by well under 1 % of its range afterwards
    assert np.array_equal(got[:lost], exact[:lost])
    assert np.max(np.abs(got - exact)) < 0.01 * np.max(np.abs(exact))
