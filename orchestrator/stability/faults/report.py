"""The fault campaign's outputs: faults.csv (one row per trial), faults.md (counts per fault kind,
the command that reproduces it) and faults.png (per trial: when the fault hit, and the outcome)."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Sequence

from .plan import KINDS
from .trial import Outcome

HEADER = ["fault", "DEM", "trials", "stopped", "clean", "intact", "from checkpoint", "from scratch", "recovered",
          "nothing lost", "bit-identical", "max |dx|/d"]


def counts(outcomes: Sequence[Outcome]) -> list[list[str]]:
    """One row per fault kind and DEM, and a total."""
    rows = []
    groups = [(k, d) for k in KINDS for d in ("reference", "liggghts")
              if any(o.kind == k and o.dem == d for o in outcomes)]
    for kind, dem in groups + [("all", "both")]:
        sel = [o for o in outcomes if (kind == "all" or (o.kind == kind and o.dem == dem))]
        ref = [o for o in sel if o.dem == "reference"]
        dx = [o.max_dx_d for o in sel if o.dem == "liggghts" and not math.isnan(o.max_dx_d)]
        rows.append([kind, dem, str(len(sel)), *(str(sum(getattr(o, a) for o in sel))
                                                 for a in ("stopped", "clean", "intact")),
                     str(sum(not math.isnan(o.restart_from_s) for o in sel)),
                     str(sum(math.isnan(o.restart_from_s) and o.recovered for o in sel)),
                     str(sum(o.recovered for o in sel)), str(sum(o.nothing_lost for o in sel)),
                     f"{sum(bool(o.identical) for o in ref)} of {len(ref)}" if ref else "-",
                     f"{max(dx):.2g}" if dx else "-"])
    return rows


def markdown_table(rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def write_csv(outcomes: Sequence[Outcome], path: Path) -> None:
    rows = [o.row() for o in outcomes]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def write_figure(outcomes: Sequence[Outcome], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 0.28 * len(outcomes) + 1.8), sharey=True)
    colours = dict(zip(KINDS, ("C0", "C1", "C2", "C3", "C4")))
    for o in outcomes:
        mark = "o" if o.ok() else "x"
        ax1.plot([o.stop_time_s * 1e3], [o.index], mark, color=colours[o.kind], ms=7)
        if not math.isnan(o.restart_from_s):
            ax1.plot([o.restart_from_s * 1e3, o.stop_time_s * 1e3], [o.index] * 2, "-", color=colours[o.kind],
                     lw=1)
        else:
            ax1.plot([0, o.stop_time_s * 1e3], [o.index] * 2, ":", color="grey", lw=1)
        dx = o.max_dx_d
        shown = 1e-9 if o.identical else dx
        if not math.isnan(dx):
            ax2.plot([shown], [o.index], "s" if o.identical else "D", color=colours[o.kind], ms=6)
    for k in KINDS:
        ax1.plot([], [], "o", color=colours[k], label=k)
    ax1.plot([], [], "kx", label="a check failed")
    ax1.set_xlabel("simulated time at the stop (ms); line back to the checkpoint restarted from\n"
                   "(dotted: none, started again)")
    ax1.set_ylabel("trial")
    ax1.legend(fontsize=7, loc="lower right")
    ax2.set_xscale("log")
    ax2.axvline(1e-9, color="grey", lw=0.5)
    ax2.set_xlim(3e-10, 1.0)
    ax2.set_xlabel("final max |x - x_uninterrupted| / d\n(squares at 1e-9: bit-identical, reference DEM)")
    ax1.invert_yaxis()
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


METHOD = """Each trial runs the scene (`cases/faults`) as `sandstorm run` in a fresh directory,
waits a seeded fraction of the uninterrupted run's live time (from `pids.json`), and injects one
fault: SIGKILL of the coupler, of the LIGGGHTS worker (LIGGGHTS trials only: the reference DEM
runs inside the coupler) or of sandFoam, SIGTERM of the coupler, or a full disk: a tmpfs mounted
on the run directory before the run, sized at the bytes the run holds when it goes live plus a
seeded fraction of what it writes afterwards, so that some write fails with ENOSPC (the tmpfs is
then enlarged, the disk "freed", for the restart). Checked after the fault: **stopped** (exit
within 30 s; SIGKILLed coupler: status -9; otherwise a positive code, an `error:` or
`interrupted:` line, no traceback, `failure.txt`), **clean** (the coupler, sandFoam and DEM pids
of `pids.json` gone within 10 s), **intact** (every .vtp/.vtu/.vtm/.pvd/.json/.csv under the run
directory parses, no temporary file, outside `checkpoint.tmp/` and `post/incomplete/`). Then
the run is completed with `--restart` (or `--overwrite` when no checkpoint was committed) and
checked: **recovered** (exit 0), **nothing lost** (particle count in `summary.json` and in every
snapshot, `transport.csv` strictly increasing at exactly the uninterrupted run's times, the same
snapshot steps and `.pvd` entries, the directory intact again), and the final state against the
uninterrupted reference run of the same DEM: **bit-identical** (every snapshot's ids, positions,
velocities, spins, `transport.csv` and the final gas `U`) is required of the reference DEM; for
LIGGGHTS the largest final position difference is reported in grain diameters (a LIGGGHTS restart
recomputes the restart step's forces from full-step velocities: a faithful continuation, not
round-off). "from checkpoint" / "from scratch" count the completions by `--restart` / by
`--overwrite`."""


def write_report(outcomes: Sequence[Outcome], where: Path, command: str, wall_s: float) -> Path:
    where.mkdir(parents=True, exist_ok=True)
    write_csv(outcomes, where / "faults.csv")
    write_figure(outcomes, where / "faults.png")
    ok = sum(o.ok() for o in outcomes)
    bad = [o for o in outcomes if not o.ok()]
    text = [
        "# Fault campaign",
        "",
        "Made by (from the repository's root; mounts a tmpfs, so as root):",
        "",
        f"    {command}",
        "",
        f"{len(outcomes)} trials, {ok} passed every check; {wall_s / 60:.1f} min of wall time.",
        "",
        METHOD,
        "",
        markdown_table(counts(outcomes)),
        "",
        "![per trial: where the fault stopped the run, and the final state against the uninterrupted"
        " run](faults.png)",
        "",
        "Per trial: `faults.csv`.",
    ]
    if bad:
        text += ["", "Trials with a failed check:", ""]
        text += [f"- trial {o.index} ({o.kind}, {o.dem}): {'; '.join(o.problems)}" for o in bad]
    path = where / "faults.md"
    path.write_text("\n".join(text) + "\n")
    return path
