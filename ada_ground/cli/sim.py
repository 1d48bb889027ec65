"""`ada-ground sim`: run the simulated ADA in batch, sweep gains, rerun the validation,
and serve it (``sim serve``, in :mod:`ada_ground.cli.sim_serve`)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from ada_ground.cli._errors import on_interrupt
from ada_ground.cli._text import plural
from ada_ground.cli._typer import new_app
from ada_ground.cli.sim_serve import serve
from ada_ground.errors import UsageError
from firmware_protocol.builds import PAPER, PERSONALITIES

HELP = "Run the simulated ADA: batch dives, sweeps, or serve it on TCP / a pty"

sim_app = new_app(name="sim", help=HELP)



def _check_choice(name: str, value: str | None, allowed: tuple[str, ...]) -> str | None:
    if value is not None and value not in allowed:
        raise UsageError(f"--{name}: {value!r} is not allowed (allowed: {', '.join(allowed)})")
    return value


PLAN_HELP = "a shipped plan (hold, sine, waves, hold-2017, sine-2017) or a plan file (TOML)"
PlanOpt = Annotated[str, typer.Option("--plan", help=PLAN_HELP)]
OutOpt = Annotated[Path, typer.Option("--out", help="output folder (one log folder per trial)")]
ControllerOpt = Annotated[str | None, typer.Option(
    "--controller", help="fl | affl [default: the plan's]")]
PersOpt = Annotated[str | None, typer.Option(
    "--personality", help=" | ".join(PERSONALITIES) + " [default: the plan's]")]
TrialsOpt = Annotated[int | None, typer.Option(
    "--trials", min=1, help="number of dives [default: the plan's]")]
SeedOpt = Annotated[int | None, typer.Option(
    "--seed", min=0, help="random seed [default: the plan's]")]


sim_app.command("serve")(serve)


@sim_app.command("run")
def run(plan: PlanOpt, out: OutOpt, controller: ControllerOpt = None,
        personality: PersOpt = None, trials: TrialsOpt = None, seed: SeedOpt = None,
        overwrite: Annotated[bool, typer.Option("--overwrite",
                                                help="replace existing folders")] = False,
        ) -> None:
    """Simulate a plan's dives and write OUT/trial-000, ... (log folders + truth.parquet)."""
    from rich.progress import Progress

    from ada_ground.sim.batch import simulate_plan, write_trials
    from ada_ground.sim.plan import load_plan

    _check_choice("controller", controller, ("fl", "affl"))
    _check_choice("personality", personality, PERSONALITIES)
    p = load_plan(plan)
    started = time.time()
    with on_interrupt(lambda: _left_by_run(out, started)), Progress(transient=True) as bar:
        task = bar.add_task("simulating", total=None)
        result = simulate_plan(p, personality=personality, controller=controller,
                               trials=trials, seed=seed)
        bar.update(task, total=result.n_trials, completed=0, description="writing logs")
        paths = write_trials(result, out, p, overwrite=overwrite,
                             progress=lambda i: bar.update(task, completed=i + 1))
    typer.echo(f"{plural(len(paths), 'log folder')} in {out} ({result.personality}, "
               f"{result.controller}, {p.name})")


def _left_by_run(out: Path, started: float) -> str:
    """What an interrupted `sim run` wrote: the log folders finished since ``started``."""
    done = sorted(p.parent.name for p in out.glob("trial-*/meta.json")
                  if p.stat().st_mtime >= started - 1.0)
    if not done:
        return f"sim run: nothing was written to {out}"
    return (f"sim run: {plural(len(done), 'complete log folder')} in {out} ({done[0]} .. "
            f"{done[-1]}), the rest not written; run again with --overwrite for all of them")


@sim_app.command("sweep")
def sweep(plan: Annotated[list[str], typer.Option("--plan", help=PLAN_HELP + "; repeat")],
          grid: Annotated[list[str], typer.Option(
              "--grid", help="NAME=v1,v2,... parameter values; repeat")],
          personality: Annotated[str, typer.Option("--personality")] = PAPER,
          trials: Annotated[int, typer.Option("--trials", min=1)] = 4,
          seed: Annotated[int, typer.Option("--seed", min=0)] = 1,
          out: Annotated[Path | None, typer.Option("--out", help="CSV of the table")] = None,
          ) -> None:
    """Grid-search gains on the plans' dives; prints the cost table, best first."""
    from rich.console import Console
    from rich.table import Table

    from ada_ground.experiments.sweep import parse_grid, run_sweep
    from ada_ground.sim.plan import load_plan

    _check_choice("personality", personality, PERSONALITIES)
    plans = [load_plan(p) for p in plan]
    frame = run_sweep(plans, parse_grid(grid), personality=personality, trials=trials,
                      seed=seed)
    if out is not None:
        frame.to_csv(out, index=False)
    table = Table(title=f"sweep ({personality}, {trials} trials per point)")
    for col in frame.columns:
        table.add_column(str(col))
    for _, row in frame.head(20).iterrows():
        table.add_row(*(f"{v:.4g}" if isinstance(v, float) else str(v) for v in row))
    Console(width=max(120, 14 * len(frame.columns))).print(table)


@sim_app.command("validate")
def validate(out: Annotated[Path, typer.Option("--out")] = Path("docs/validation.md"),
             trials: Annotated[int, typer.Option("--trials", min=1)] = 4,
             seed: Annotated[int | None, typer.Option(
                 "--seed", min=0, help="one seed for every plan (default: each plan's own)")
             ] = None) -> None:
    """Rerun the paper's three experiments and write the validation report."""
    from ada_ground.experiments.validate import write_report

    write_report(out, trials=trials, seed=seed)
    typer.echo(f"wrote {out}")


def register(app: typer.Typer) -> None:
    """Add `sim` (run, sweep, validate, and serve from sim_serve.py) to the main app."""
    app.add_typer(sim_app, name="sim", help=HELP)
