"""Make the screenshots of docs/analysis.md: the dives with the CLI, one recording per tab
(the blueprint's active tab selects it; nothing can be clicked), the native viewer by
/work/shared/tools/rerun-screenshot, and the HTML report by headless Chromium.

Run from the repository: ``.venv/bin/python docs/img/make_screenshots.py [REPORT...]``
(REPORT: sine, hold, waves, campaign; default all). Work files go to /tmp/ada-shots.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
IMG = ROOT / "docs" / "img"
WORK = Path("/tmp/ada-shots")
ADA = str(Path(sys.executable).with_name("ada-ground"))
SHOT = "/work/shared/tools/rerun-screenshot"
# report -> ([(plan, controller, trials)], seconds the viewer gets to load)
REPORTS = {
    "sine": ([("sine", "affl", 2), ("sine", "fl", 2)], 15),
    "hold": ([("hold", "affl", 2), ("hold", "fl", 2), ("hold-2017", "affl", 2),
              ("hold-2017", "fl", 2)], 15),
    "waves": ([("waves", "affl", 2), ("waves", "fl", 2)], 15),
    "campaign": ([("hold-2017", "affl", 50), ("hold-2017", "fl", 50)], 40),
}


def shrink(png: Path) -> None:
    """256 colours without dithering: the same picture in about a third of the bytes."""
    from PIL import Image

    im = Image.open(png).convert("RGB")
    im.quantize(colors=256, method=Image.Quantize.MEDIANCUT,
                dither=Image.Dither.NONE).save(png, optimize=True)


def run(*args: str) -> None:
    subprocess.run(args, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)


def main(names: list[str]) -> None:
    from analysis.inputs import load_inputs
    from analysis.pipeline import analyse
    from analysis.rerun_blueprint import tabs
    from analysis.rerun_writer import write_recording

    for name in names:
        dives, wait_s = REPORTS[name]
        inputs = []
        for plan, ctrl, n in dives:
            out = WORK / name / f"{plan}-{ctrl}"
            run(ADA, "sim", "run", "--plan", f"plans/{plan}.toml", "--controller", ctrl,
                "--trials", str(n), "--out", str(out), "--overwrite")
            inputs.append(str(out))
        run(ADA, "analyse", "report", *inputs, "--out", str(WORK / name / "report"))
        report = analyse(load_inputs(inputs))
        titles = [t.name for t in tabs(report)] + ["signals"]
        for i, title in enumerate(titles):
            rrd = WORK / name / f"tab-{i}.rrd"
            write_recording(report, rrd, active_tab=i)
            png = IMG / f"{name}-{i}-{title.replace(' · ', '-').replace(' ', '-')}.png"
            run(SHOT, str(rrd), str(png), str(wait_s))
            shrink(png)
            print(png.relative_to(ROOT))
        if name == "sine":
            html = WORK / name / "report" / "report.html"
            subprocess.run(["/usr/bin/chromium", "--headless", "--no-sandbox", "--disable-gpu",
                            "--disable-background-networking",
                            f"--screenshot={IMG / 'sine-html.png'}", "--window-size=1600,1000",
                            f"file://{html}"], check=True, capture_output=True)
            shrink(IMG / "sine-html.png")


if __name__ == "__main__":
    main(sys.argv[1:] or list(REPORTS))
