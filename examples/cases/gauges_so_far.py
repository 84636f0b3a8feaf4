"""Draw the gauges of a run that has not finished, from its last checkpoint.

A run writes ``gauges/NAME.csv`` and ``plots/gauge_NAME.png`` when it ends; a long run that
was stopped (Ctrl-C, SIGTERM) keeps its checkpoints when it had ``output.checkpoint_every``,
and they hold every gauge's series up to the checkpoint's time. This draws them, one panel per
group of names given, against time (what the gauges cannot do before the run has ended)::

    python examples/cases/gauges_so_far.py RUN_FOLDER OUT.png p_face_low,p_face_mid F_building

``RUN_FOLDER`` is the run's ``--out`` folder (its hidden temporary folder beside it is found, as
``sphframe run --resume`` finds it) or that temporary folder itself.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sphframe.io import checkpoint  # noqa: E402


def _folder(run: Path) -> Path:
    if (run / checkpoint.FOLDER).is_dir():
        return run
    found = sorted(run.parent.glob(f".{run.name}.tmp-*/{checkpoint.FOLDER}"))
    if not found:
        raise SystemExit(f"no checkpoint for {run}")
    return found[-1].parent


def main(argv: list[str]) -> int:
    run, out, groups = Path(argv[0]), Path(argv[1]), [g.split(",") for g in argv[2:]]
    data = checkpoint.load(_folder(run))
    sim = data["sim"]
    series = sim["gauges"]["series"]
    fig, axes = plt.subplots(len(groups), 1, figsize=(7, 3 * len(groups)), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, names in zip(axes, groups, strict=True):
        for name in names:
            t, v = (np.asarray(a, dtype=float) for a in series[name])
            ok = np.isfinite(v)
            first = f", first reading at t = {t[ok][0]:.3f} s" if ok.any() else ", no reading"
            print(f"{name}: {len(t)} samples to t = {t[-1]:.4f} s{first}")
            ax.plot(t, v, label=name)
        ax.grid(alpha=0.3)
        ax.legend()
    axes[0].set_xlim(0, None)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(
        f"{run.name}: gauges to t = {sim['t']:.3f} s (step {sim['step']}), from its checkpoint",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
