"""d̂ from its best source: the exact 40 Hz replay wherever 40 Hz depth exists; the
logged 2 Hz d̂ only without it, then flagged aliased with what folds onto each peak."""

import numpy as np
import pandas as pd
import pytest

from ada_ground.control.replay import replay
from analysis.dhat import aliases_hz
from analysis.inputs import Trial
from analysis.pipeline import analyse_trial
from firmware_protocol.params import complete

PARAMS = complete({"CTRL_KIND": 1, "CTRL_PHI": 0.5, "CTRL_DELTA": 0.0})
F_KNOWN = 1.6  # Hz: with a depth that moves at exactly 1.6 Hz every signal of the loop
# is periodic at 1.6 Hz in steady state, so d̂'s strongest line is 1.6 Hz (harmonics 3.2,
# 4.8, ... are weaker); sampled at 2 Hz without an anti-alias filter it reads 0.4 Hz


@pytest.fixture(scope="module")
def frames():
    t = np.arange(2560) * 0.025
    z = 0.25 + 0.002 * np.sin(2 * np.pi * F_KNOWN * t) + 0.01 * np.exp(-t / 5)
    law = replay(t, z, PARAMS, "paper")
    samples = pd.DataFrame({"t_s": t, "z_m": z, "gamma_deg": law["alpha_cmd_deg"]})
    records = law.iloc[::20][["t_s", "z_m", "zdot_m_s", "d_hat_n_s"]].assign(
        gamma_deg=law["alpha_cmd_deg"].iloc[::20]).reset_index(drop=True)
    return samples, records, law


def _trial(records, samples):
    return Trial("t", "AFFL", "hold", "test", "logfolder", "paper", dict(PARAMS), records,
                 samples)


def test_the_known_component_shows_at_its_frequency_from_the_replay(frames):
    samples, records, law = frames
    r = analyse_trial(_trial(records, samples))
    assert r.dhat.source == "replay" and r.dhat.fs_hz == pytest.approx(40.0)
    assert not r.dhat.aliased
    assert r.spectrum.peaks[0].freq_hz == pytest.approx(F_KNOWN, abs=r.spectrum.df_hz)
    assert r.row()["dhat_aliased"] is False and "dhat_peak_aliases_hz" not in r.row()
    # the logged values are the replay's at the log instants
    assert r.dhat.check.n == len(records) and r.dhat.check.max_abs_diff_n_s == 0.0
    assert r.welch["d_hat"].peaks[0].freq_hz == pytest.approx(F_KNOWN, abs=r.welch["d_hat"].df_hz)


def test_from_the_2_hz_records_alone_it_is_flagged_aliased_with_its_source_band(frames):
    _, records, _ = frames
    r = analyse_trial(_trial(records, None))
    assert r.dhat.source == "logged" and r.dhat.aliased and r.dhat.fs_hz == pytest.approx(2.0)
    top = r.spectrum.peaks[0].freq_hz
    assert top == pytest.approx(2.0 - F_KNOWN, abs=r.spectrum.df_hz)  # 1.6 Hz reads 0.4 Hz
    row = r.row()
    assert row["dhat_aliased"] is True
    assert any(abs(f - F_KNOWN) <= r.spectrum.df_hz for f in row["dhat_peak_aliases_hz"][0])


def test_aliases_are_every_frequency_that_folds_onto_a_peak():
    assert aliases_hz(0.4, 2.0, 5.0) == pytest.approx((0.4, 1.6, 2.4, 3.6, 4.4))
    assert aliases_hz(0.0, 2.0, 4.0) == pytest.approx((0.0, 2.0, 4.0))
    assert aliases_hz(1.6, 2.0, 3.0)[0] == pytest.approx(0.4)  # a frequency above fs/2 folds
