"""Which of a scene's errors a study plots, and the ``NAME@end`` aliases.

Every scene reports several errors (``Scene.errors``); a study records all of them and plots
one, the scene's *primary* error, unless ``--error NAME`` picks another. A scene class may
declare its own with a class attribute ``primary_error = "NAME"``; for the first-party scenes
the choice is made here:

=============  ====================  ==========================================================
scene          primary error         what it measures
=============  ====================  ==========================================================
diffusion      ``L2@end``            RMS of :math:`T - T_\\mathrm{exact}(t_\\mathrm{end})` over
                                     the interior (hot corners excluded), in units of
                                     :math:`T_b`, against the transient Fourier series
dam_break      ``front_rms``         relative RMS of the surge front :math:`Z(T)` against
                                     Martin & Moyce (1952) at the measured times
                                     :math:`T \\le \\min(3, T_\\mathrm{end})`
hydrostatic    ``p_profile_max_wc``  largest centre-line pressure error against the exact
                                     profile of the weakly compressible column, in units of
                                     :math:`\\rho_0 g H_0` (``p_profile_rms`` compares with the
                                     incompressible :math:`\\rho_0 g(H_0 - y)`, whose
                                     :math:`gH_0/2c_0^2` model error does not converge away)
poiseuille     ``Linf``              largest :math:`|u_i - u(y_i, t_\\mathrm{end})|` over the
                                     fluid, in units of :math:`u_\\max`, against the series
taylor_green   ``L1``                mean :math:`|\\mathbf v_i - \\mathbf u(\\mathbf x_i, t)|`
                                     over the particles, relative to :math:`Ue^{bt}` (the
                                     decay error, a maximum, is not monotone in resolution)
=============  ====================  ==========================================================

``NAME@end``: a scene that names errors by the time they were taken (``L2@t=0.4608``) reports
its final error under a name that changes with the end time (a run stopped at steady state);
the study adds ``NAME@end`` for the errors taken at the run's final time, so one name covers
every run.
"""

from __future__ import annotations

from typing import Any

PRIMARY_ERRORS = {
    "diffusion": "L2@end",
    "dam_break": "front_rms",
    "hydrostatic": "p_profile_max_wc",
    "poiseuille": "Linf",
    "taylor_green": "L1",
}


def primary_error(scene: str) -> str | None:
    """The scene's declared primary error, else the table above, else None (first reported)."""
    from sphframe import registry

    try:
        declared = getattr(registry.get("scenes", scene), "primary_error", None)
    except Exception:  # noqa: BLE001 - an unusable scene is refused elsewhere
        declared = None
    if isinstance(declared, str) and declared:
        return declared
    return PRIMARY_ERRORS.get(scene)


def with_end_aliases(errors: dict[str, float], t: float) -> dict[str, float]:
    """``errors`` plus ``NAME@end`` for each ``NAME@t=X`` taken at the final time t."""
    out = dict(errors)
    stamp = f"@t={t:.4g}"
    for key, value in errors.items():
        if key.endswith(stamp):
            out.setdefault(key[: -len(stamp)] + "@end", value)
    return out


def pick(errors: dict[str, Any], name: str | None) -> tuple[str | None, float]:
    """(name, value) of the chosen error in one run's errors (NaN when it has none)."""
    if name is None:
        name = next(iter(errors), None)
    v = errors.get(name) if name is not None else None
    return name, float(v) if isinstance(v, (int, float)) else float("nan")
