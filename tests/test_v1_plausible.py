"""EEPROM v1 has no header or checksum: `analyse report` judges an image by what the board
can produce and refuses the rest in one line, unless --force (issue 14, item 2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from firmware_protocol import eeprom_v1 as v1
from firmware_protocol import logfolder as lf
from firmware_protocol.board import MAX_COUNT, STEP_DEG
from firmware_protocol.errors import ImplausibleError
from tests._cli import one_line, run_cli


@pytest.fixture(scope="module")
def real_image() -> bytes:
    """A dive of the published build on the simulated ADA, as its EEPROM holds it."""
    from ada_ground.sim.batch import simulate, trial_folder
    from firmware_protocol.builds import PUBLISHED_BUILD

    res = simulate(PUBLISHED_BUILD, personality="ada-affl-2017", trials=1, seed=4,
                   trim_sd_cm3=0.1)
    images, _ = trial_folder(res, 0)
    return images[lf.EEPROM_BIN]


def test_a_real_image_and_every_gear_step_pass(real_image: bytes) -> None:
    log = v1.decode(real_image)
    assert log.complete
    v1.check_plausible(log)
    counts = np.arange(MAX_COUNT + 1)
    for dtype in (np.float64, np.float32):  # the sketch's double, our firmware's float
        gamma = counts.astype(dtype) * dtype(STEP_DEG) - dtype(57.5)
        assert (v1.gamma_grid_counts(v1.truncate(gamma)) == counts).all()
    assert (v1.gamma_grid_counts(v1.truncate(np.array([-57.6, 57.52, 0.0]))) == -1).all()


def _with(image: bytes, record: int, field: int, count: int) -> bytes:
    b = bytearray(image)
    b[16 * record + 4 * field:16 * record + 4 * field + 4] = int(count).to_bytes(4, "big",
                                                                               signed=True)
    return bytes(b)


@pytest.mark.parametrize(("field", "count", "byte", "words"), [
    (0, 14 * 10_000, 16 * 7, "z = 14.0000 m is beyond the MS5803-01BA's 1300 mbar"),
    (1, -11 * 10_000, 16 * 7 + 4, "zdot = -11.0000 m/s is faster than the observer"),
    (2, 575_001, 16 * 7 + 8, "alpha = 57.5001 deg is beyond the clip"),
    (3, None, 16 * 7 + 12, "is no step of the gear"),
    (0, None, 16 * 7, "depth jumps"),
])
def test_each_rule_names_the_record_and_its_byte(real_image: bytes, field: int,
                                                 count: int | None, byte: int,
                                                 words: str) -> None:
    counts = v1.decode(real_image).counts
    if count is None:  # one unit off the gamma grid / depth 0.8 m deeper than zdot allows
        count = counts[7, field] + (1 if field == 3 else 8000)
    with pytest.raises(ImplausibleError) as info:
        v1.check_plausible(v1.decode(_with(real_image, 7, field, count)))
    assert info.value.offset == byte and "record 7" in str(info.value)
    assert words in str(info.value)


@pytest.mark.parametrize("kind", ["random", "zeros"])
def test_analyse_report_refuses_a_2048_byte_file_that_is_no_v1_log_unless_forced(
        kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    data = (np.random.default_rng(2048).bytes(2048) if kind == "random" else bytes(2048))
    image = tmp_path / f"{kind}2048.bin"
    image.write_bytes(data)
    out = tmp_path / "r"
    code, _, err = run_cli(["analyse", "report", str(image), "--out", str(out)], capsys,
                           monkeypatch)
    line = one_line(err)
    assert code == 2 and f"{kind}2048.bin: eeprom-v1: byte " in line
    assert "not a log of the published firmware (--force analyses it anyway)" in line
    assert not out.exists()
    if kind == "zeros":  # gamma 0.0000 is between two steps: refused, but --force reads it
        code, stdout, err = run_cli(["analyse", "report", str(image), "--out", str(out),
                                     "--force"], capsys, monkeypatch)
        assert code == 0, err
        assert (out / "metrics.json").is_file() and (out / "report.html").is_file()


def test_the_real_image_through_the_cli(real_image: bytes, tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str],
                                        monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "ADA_EEPROM.bin").write_bytes(real_image)
    code, _, err = run_cli(["analyse", "report", str(tmp_path / "ADA_EEPROM.bin"), "--out",
                            str(tmp_path / "r")], capsys, monkeypatch)
    assert code == 0, err
    assert (tmp_path / "r" / "metrics.json").is_file()
