"""The rheology curve: the regularised Herschel-Bulkley law the solver uses against the
unregularised one (dotted), shear stress and effective viscosity against shear rate."""
from __future__ import annotations

import numpy as np

from sph.rheology import hb_viscosity_np

from . import finish, new_figure


def rheology_figure(phases: list[dict], attrs: dict, resolution: str | None = None,
                    gdot_range: tuple[float, float] = (1e-4, 1e3)):
    """Stress ``mu_eff |gdot|`` (left axis) and ``mu_eff`` (right axis) of each phase.

    Parameters
    ----------
    phases
        Materials as in a run file (``tau_y``, ``k``, ``n``, ``mu_reg``, ``name``).
    attrs
        Dataset attributes for the subtitle (``dp``, ``c0``, ``mu_reg_surge``).
    """
    fig, ax = new_figure(figsize=(6.0, 4.0), constrained_layout=True)
    ax2 = ax.twinx()
    gdot = np.logspace(np.log10(gdot_range[0]), np.log10(gdot_range[1]), 400)
    for i, ph in enumerate(phases):
        col = f"C{i}"
        mu = hb_viscosity_np(gdot, ph["tau_y"], ph["k"], ph["n"], ph["mu_reg"])
        mu0 = ph["tau_y"] / gdot + ph["k"] * gdot ** (ph["n"] - 1.0)
        label = f"{ph.get('name', i)}: tau_y = {ph['tau_y']:.3g} Pa"
        ax.loglog(gdot, mu * gdot, color=col, label=f"{label}, regularised")
        ax.loglog(gdot, mu0 * gdot, color=col, ls=":", label=f"{label}, unregularised")
        ax2.loglog(gdot, mu, color=col, ls="--", alpha=0.6)
        g_c = gdot[np.argmax(mu < ph["mu_reg"])]
        ax.axvline(g_c, color=col, lw=0.5, alpha=0.5)
    ax.set_xlabel("shear rate |gdot| [1/s]")
    ax.set_ylabel("shear stress |tau| [Pa] (solid, dotted)")
    ax2.set_ylabel("effective viscosity mu_eff [Pa s] (dashed)")
    ax2.grid(False)
    ax.legend(loc="upper left")
    return finish(fig, "Regularised Herschel-Bulkley law", attrs, resolution)
