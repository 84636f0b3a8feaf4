"""A tiny scene for the tests of sphframe-scalar: fluid at rest on a periodic lattice, and
the moments of the dye."""

from typing import Any, Literal

import numpy as np
from pydantic import Field

from sphframe.api import ParticleSet, Recorder, Scene


def blob_moments(state, centre) -> tuple[np.ndarray, float, float]:
    """Per-axis variance of the dye about ``centre`` (minimum image in the periodic box), its
    peak and its total, weighted by the particle masses."""
    p, f = state.particles, state.free
    x, c, m = p["x"][f], p["c"][f], p["m"][f]
    d = x - np.asarray(centre)
    per = state.period
    d -= per * np.round(d / np.where(per > 0, per, 1.0))
    total = float(np.dot(m, c))
    return (m * c) @ (d * d) / total, float(c.max()), total


class BlobRecord(Recorder):
    """Time, per-axis variance and peak of the dye after every step."""

    def __init__(self, centre):
        self.centre = centre
        self.t, self.var, self.peak = [], [], []

    def start(self, state):
        self.record(state)

    def record(self, state):
        var, peak, _ = blob_moments(state, self.centre)
        self.t.append(state.t)
        self.var.append(var)
        self.peak.append(peak)


class RestingBox(Scene):
    """Fluid at rest filling the periodic square [0, L]^2 on an n x n lattice: only the passive
    scalar is composed (no velocity field), so the particles never move."""

    kind: Literal["resting_box"] = "resting_box"
    sections = ("kernel", "neighbour_search", "equations", "boundaries", "integrator", "time_step")
    t_end: float = Field(1.0, gt=0, description="simulated time [s]")
    n: int = Field(50, ge=8, le=1000, description="particles per side [-]")
    length: float = Field(1.0, gt=0, description="side L of the box [m]")
    rho0: float = Field(1000.0, gt=0, description="density [kg/m^3]")
    probe: list[float] = Field([0.5, 0.5], description="centre of the recorded moments [m]")

    def defaults(self) -> dict[str, Any]:
        return {
            "kernel": {"kind": "cubic_spline", "h_factor": 1.3},
            "neighbour_search": {"kind": "cell_list"},
            "equations": [{"kind": "passive_scalar", "D": 1e-3}],
            "boundaries": [{"kind": "periodic", "axes": [0, 1]}],
            "integrator": {"kind": "euler"},
            "time_step": {"kind": "adaptive"},
        }

    def spacing(self) -> float:
        return self.length / self.n

    def box(self):
        return np.zeros(2), np.full(2, self.length)

    def build(self, ctx) -> ParticleSet:
        s = (np.arange(self.n) + 0.5) * ctx.dx
        X, Y = np.meshgrid(s, s, indexing="ij")
        x = np.column_stack([X.ravel(), Y.ravel()])
        k = len(x)
        return ParticleSet.from_groups(
            2,
            {
                "fluid": {
                    "x": x,
                    "m": np.full(k, self.rho0 * ctx.dx**2),
                    "rho": np.full(k, self.rho0),
                }
            },
        )

    def recorder(self) -> BlobRecord:
        return BlobRecord(self.probe)

    def errors(self, state, record) -> dict[str, float]:
        return {}
