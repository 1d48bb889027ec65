"""`ada-ground sim run` on every shipped plan writes complete, decodable log folders."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from ada_ground.cli.main import app
from ada_ground.logfolder import read_log_folder
from firmware_protocol import eeprom_v1, eeprom_v2, ramlog

PLANS = Path(__file__).resolve().parent.parent / "plans"


@pytest.mark.parametrize("plan,personality", [("hold", "paper"), ("sine", "ada-affl-2017"),
                                              ("waves", "paper")])
def test_sim_run_writes_folders(tmp_path: Path, plan: str, personality: str) -> None:
    out = tmp_path / plan
    res = CliRunner().invoke(app, ["sim", "run", "--plan", str(PLANS / f"{plan}.toml"),
                                   "--trials", "2", "--seed", "5", "--personality",
                                   personality, "--controller", "fl", "--out", str(out)])
    assert res.exit_code == 0, res.output
    for i in range(2):
        folder = read_log_folder(out / f"trial-{i:03d}")
        assert folder.meta["controller"] == "fl" and folder.meta["seed"] == 5
        dec = eeprom_v2.decode if personality == "paper" else eeprom_v1.decode
        assert dec(folder.images["eeprom.bin"]).n_records == 128
        assert ramlog.decode(folder.images["ram.bin"]).n_records == 2560
        assert folder.truth is not None and len(folder.truth) == 2560


def test_sim_run_bad_option_is_one_line(tmp_path: Path, capsys) -> None:
    from ada_ground.cli._errors import run_guarded

    argv = ["sim", "run", "--plan", str(PLANS / "hold.toml"), "--out", str(tmp_path)]
    for bad in (["--controller", "pid"], ["--trials", "0"]):  # ours, and typer's own check
        with pytest.raises(SystemExit) as info:
            run_guarded(lambda b=bad, **kw: app(argv + b, **kw))
        assert info.value.code == 2
        err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
        assert len(err) == 1 and err[0].startswith("ada-ground: "), err


def test_sim_sweep_prints_table(tmp_path: Path) -> None:
    csv = tmp_path / "sweep.csv"
    res = CliRunner().invoke(app, ["sim", "sweep", "--plan", str(PLANS / "hold.toml"),
                                   "--grid", "CTRL_PHI=0,0.03", "--trials", "1",
                                   "--out", str(csv)])
    assert res.exit_code == 0, res.output
    assert "cost_m" in res.output
    assert csv.read_text().count("\n") == 3  # header + 2 grid points


def test_sim_validate_writes_report(tmp_path: Path) -> None:
    out = tmp_path / "validation.md"
    res = CliRunner().invoke(app, ["sim", "validate", "--trials", "1", "--out", str(out)])
    assert res.exit_code == 0, res.output
    text = out.read_text()
    assert "## 1. Depth holding" in text and "vertical orbit" in text
