"""The flume of geometry.md: a gated reservoir, a channel at slope theta and a bed recess.

Channel frame: ``x`` along the floor (downstream positive, ``x = 0`` the upstream edge of
the bed), ``z`` normal to it (the floor at ``z = 0``); gravity is the run's tilted
``gravity`` block. From upstream:

* back wall at ``x_back = x_gate - reservoir_length``, normal to the floor;
* reservoir between the back wall and the gate at ``x_gate < 0`` (the gate is removed at
  ``t = 0``, so it is not modelled): surge material (phase 0) filled to a free surface
  that is *horizontal in the lab*, enclosing ``reservoir_area`` per unit width;
* bed recess ``0 <= x <= bed_length``, ``-bed_depth <= z <= 0``, filled flush with the
  floor with bed material (phase 1); ``bed_depth = 0`` is a plain rigid floor;
* the channel continues ``runout_length`` past the bed; particles that pass its end
  (``x_end``) leave through the outflow (masked, never renumbered).

Every length is rounded to the particle lattice (``dp``) so that wall surfaces lie half a
spacing from the nearest particles; the rounded values are the scene's ``info`` and are
stored in every output. Densities start hydrostatic for the tilted gravity: the
reservoir's pressure ``p = rho g . (r - r_s)`` below its horizontal free surface, the
bed's ``rho g cos(theta) (-z)`` below its own top (its down-slope weight is carried by
its yield stress, or not).
"""
from __future__ import annotations

import math

import numpy as np

from ..eos import tait_density
from ..options import Domain, Numerics
from ..particles import KIND_FLUID, KIND_WALL, Particles, PhaseTable
from .geometry import Scene, wall_layers

DEFAULTS = {
    "x_gate": -1.26, "reservoir_length": 0.40, "reservoir_area": 0.05, "bed_length": 0.30,
    "bed_depth": 0.0, "runout_length": 0.30,
}


def snap_to_lattice(v: float, dp: float) -> float:
    """``v`` rounded to a whole number of lattice spacings."""
    return round(v / dp) * dp


def _nearest_on_polyline(px, pz, poly):
    """Nearest point on the polyline ``poly`` (a list of (x, z)) for each point."""
    best_d2 = np.full(px.shape, np.inf)
    qx = np.zeros_like(px)
    qz = np.zeros_like(pz)
    for (ax, az), (bx, bz) in zip(poly[:-1], poly[1:], strict=True):
        ex, ez = bx - ax, bz - az
        L2 = ex * ex + ez * ez
        t = np.clip(((px - ax) * ex + (pz - az) * ez) / L2, 0.0, 1.0)
        cx, cz = ax + t * ex, az + t * ez
        d2 = (px - cx) ** 2 + (pz - cz) ** 2
        better = d2 < best_d2
        best_d2 = np.where(better, d2, best_d2)
        qx = np.where(better, cx, qx)
        qz = np.where(better, cz, qz)
    return qx, qz, np.sqrt(best_d2)


def layout(params: dict, num: Numerics) -> dict:
    """The flume's dimensions on the lattice (all in metres)."""
    p = {**DEFAULTS, **params}
    dp = num.dp
    theta = math.radians(num.slope_deg)
    x_gate = snap_to_lattice(p["x_gate"], dp)
    lr = snap_to_lattice(p["reservoir_length"], dp)
    hb = snap_to_lattice(p["bed_depth"], dp)
    lb = snap_to_lattice(p["bed_length"], dp)
    x_end = lb + snap_to_lattice(p["runout_length"], dp)
    # horizontal (lab) free surface: depth d(x) = d_gate - (x_gate - x) tan(theta)
    d_gate = p["reservoir_area"] / lr + 0.5 * lr * math.tan(theta)
    d_back = d_gate - lr * math.tan(theta)
    if d_back <= 0.0:
        raise ValueError(f"scene.reservoir_area {p['reservoir_area']} m2 does not reach the "
                         f"back wall at slope {num.slope_deg} deg (depth there {d_back:.4f} m); "
                         "allowed: area > reservoir_length^2 tan(theta) / 2")
    if x_gate >= 0.0:
        raise ValueError(f"scene.x_gate {p['x_gate']} m must be upstream of the bed (< 0)")
    back_h = p.get("back_wall_height") or 1.5 * d_gate
    x_gate, lr, hb, lb, x_end = (round(v, 12) for v in (x_gate, lr, hb, lb, x_end))
    return {"x_gate": x_gate, "x_back": round(x_gate - lr, 12), "reservoir_length": lr,
            "bed_length": lb, "bed_depth": hb, "x_end": x_end, "depth_at_gate": d_gate,
            "depth_at_back_wall": d_back, "back_wall_height": back_h,
            "reservoir_area": p["reservoir_area"]}


def estimate(params: dict, dp: float, e: float, slope_deg: float) -> tuple[float, float]:
    """``(particles, lattice points laid out)`` of the flume, in plain floats (no layout,
    no allocation; `sph.resources`). ``e``: the walls' thickness (layers x dp). The
    builder lays a lattice over the walls' whole bounding box (`flume`), so that count,
    not the particles', bounds its scratch memory."""
    p = {**DEFAULTS, **params}
    lr, area, hb = p["reservoir_length"], p["reservoir_area"], p["bed_depth"]
    d_gate = area / lr + 0.5 * lr * abs(math.tan(math.radians(slope_deg)))
    top = p.get("back_wall_height") or 1.5 * d_gate
    length = lr - p["x_gate"] + p["bed_length"] + p["runout_length"] + 2.0 * e
    walls = (length + top + 2.0 * hb) * e
    fluid = area + p["bed_length"] * hb
    return (fluid + walls) / (dp * dp), (length * (hb + e + top) + lr * d_gate) / (dp * dp)


def _lattice_range(a: float, b: float, dp: float) -> np.ndarray:
    """Cell centres ``(k + 1/2) dp`` in ``[a, b]`` on the global lattice (origin 0)."""
    k0 = math.floor(a / dp + 1e-9)
    k1 = math.ceil(b / dp - 1e-9)
    return (np.arange(k0, k1) + 0.5) * dp


def flume(params: dict, phases: PhaseTable, num: Numerics) -> Scene:
    """Build the flume (module docstring). Phase 0 is the surge, phase 1 the bed."""
    g = layout(params, num)
    dp = num.dp
    nl = wall_layers(num)
    ext = nl * dp
    theta = math.radians(num.slope_deg)
    gx, gz = num.gravity
    xb, xg, lb, hb, xe = g["x_back"], g["x_gate"], g["bed_length"], g["bed_depth"], g["x_end"]
    if hb > 0.0 and len(phases) < 2:
        raise ValueError("scene.bed_depth > 0 needs a second phase (the bed material)")

    # surge in the reservoir, below the horizontal free surface
    X, Z = np.meshgrid(_lattice_range(xb, xg, dp), _lattice_range(0.0, g["depth_at_gate"], dp),
                       indexing="ij")
    X, Z = X.ravel(), Z.ravel()
    surface = g["depth_at_gate"] - (xg - X) * math.tan(theta)
    keep = Z < surface
    sx, sz = X[keep], Z[keep]
    rho0_s = phases.rho0[0]
    sp = rho0_s * (gx * (sx - xg) + gz * (sz - g["depth_at_gate"]))
    # bed, flush with the floor
    if hb > 0.0:
        BX, BZ = np.meshgrid(_lattice_range(0.0, lb, dp), _lattice_range(-hb, 0.0, dp),
                             indexing="ij")
        bx, bz = BX.ravel(), BZ.ravel()
        bp = phases.rho0[1] * (-gz) * (0.0 - bz)
    else:
        bx = bz = bp = np.zeros(0)

    # walls: lattice points of the solid within `nl` layers of the wall surface
    top = g["back_wall_height"]
    poly = [(xb, top), (xb, 0.0)]
    poly += [(0.0, 0.0), (0.0, -hb), (lb, -hb), (lb, 0.0)] if hb > 0.0 else []
    poly += [(xe + ext, 0.0)]
    WX, WZ = np.meshgrid(_lattice_range(xb - ext, xe + ext, dp),
                         _lattice_range(-hb - ext, top, dp), indexing="ij")
    WX, WZ = WX.ravel(), WZ.ravel()
    floor = np.where((WX > 0.0) & (WX < lb), -hb, 0.0)
    solid = (WZ < floor) | (WX < xb)
    qx, qz, d = _nearest_on_polyline(WX, WZ, poly)
    wall = solid & (d < ext + 1e-9 * dp)
    wx, wz, qx, qz, d = WX[wall], WZ[wall], qx[wall], qz[wall], d[wall]
    if hb > 0.0:
        # The recess edges are convex corners of the solid: the wall particles on their
        # diagonal face the surge above and the bed beside equally, so they take the
        # normal towards the corner (as box corners do) instead of one face's normal,
        # which would put the bed's corner particle half a spacing "behind" the floor.
        for vx, sgn in ((0.0, -1.0), (lb, 1.0)):
            ax_, az_ = (wx - vx) * sgn, -wz
            diag = (ax_ > 0.0) & (az_ > 0.0) & (np.abs(ax_ - az_) < 0.5 * dp)
            qx[diag], qz[diag] = vx, 0.0
            d[diag] = np.hypot(wx[diag] - vx, wz[diag])
    wnx, wnz = (qx - wx) / d, (qz - wz) / d

    nf_s, nf_b, nw = len(sx), len(bx), len(wx)
    kind = np.concatenate([np.full(nf_s + nf_b, KIND_FLUID), np.full(nw, KIND_WALL)])
    phase = np.concatenate([np.zeros(nf_s, int), np.ones(nf_b, int), np.zeros(nw, int)])
    fp = np.concatenate([sp, bp])
    rho_f = np.array([tait_density(pp, phases.rho0[ph], num.c0, num.gamma)
                      for pp, ph in zip(fp, phase[: nf_s + nf_b], strict=True)])
    rho = np.concatenate([rho_f, np.full(nw, phases.rho0[0])])
    zeros_f = np.zeros(nf_s + nf_b)
    pa = Particles.from_arrays(
        x=np.concatenate([sx, bx, wx]), z=np.concatenate([sz, bz, wz]), kind=kind,
        phase=phase, rho=rho, mass=rho * dp**2, p=np.concatenate([fp, np.zeros(nw)]),
        wnx=np.concatenate([zeros_f, wnx]), wnz=np.concatenate([zeros_f, wnz]),
        wd=np.concatenate([zeros_f, d]))
    dom = Domain(xb - ext, xe + ext, -hb - ext, top + 2.0 * g["depth_at_gate"],
                 outflow_x=xe)
    info = {**g, "surge_particles": nf_s, "bed_particles": nf_b, "wall_particles": nw,
            "slope_deg": num.slope_deg}
    return Scene(pa, dom, info)
