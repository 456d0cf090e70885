"""Exact reference solutions for verification (validation.md sections 0.1, 1, 2.1, 3.2).

Plain numpy/scipy on purpose: these functions are the yardstick the solver is measured
against, so they must not share code paths (numba, the solver's rheology kernels) with the
thing they check.

Conventions follow validation.md:

* SI units throughout; dynamic viscosities in Pa s, ``k`` in Pa s^n, stresses in Pa.
* ``gdot`` is the scalar shear rate ``sqrt(2 D:D)``, so simple shear ``u = G y`` has
  ``gdot = G`` (section 0.1).
* Film: ``z`` is normal to the bed (``z = 0`` at the no-slip bed, ``z = depth`` at the free
  surface), slope angle in degrees.
* Channel (HB Poiseuille): ``y`` from the centre line, plates at ``y = +-half_width``,
  driving gradient ``G = -dp/dx`` or ``rho f`` in Pa/m.
* Channel (Morris et al. transient tests): plates at ``y = 0`` and ``y = L``.
* "Capped" means the project's regularised law, ``mu_eff = min(tau_y/gdot + k gdot^(n-1),
  mu_reg)``, a bi-viscous model: Newtonian with viscosity ``mu_reg`` below the critical
  shear rate ``gdot_c`` and exact HB above it.

Profiles are vectorised in the coordinate; the material and geometry parameters are
scalars. Scalar input gives a Python ``float``, array input an ``ndarray``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

__all__ = [
    "MARTIN_MOYCE_SMALL_T",
    "MARTIN_MOYCE_SMALL_Z",
    "MARTIN_MOYCE_T",
    "MARTIN_MOYCE_Z",
    "capped_critical_shear_rate",
    "capped_film_profile",
    "capped_film_surface_speed",
    "capped_hb_stress",
    "capped_poiseuille_centre_speed",
    "capped_poiseuille_profile",
    "creep_speed",
    "critical_depth",
    "hb_film_plug_thickness",
    "hb_film_profile",
    "hb_film_surface_speed",
    "hb_poiseuille_plug_half_width",
    "hb_poiseuille_plug_speed",
    "hb_poiseuille_profile",
    "hb_stress",
    "inverse_capped_flow_curve",
    "martin_moyce_front",
    "morris_couette",
    "morris_poiseuille",
    "static_yield_number",
]

G_EARTH = 9.81  # validation.md "Conventions": g = 9.81 m/s^2, not 9.80665

# --------------------------------------------------------------------------------------
# Martin & Moyce (1952) dam-break front, validation.md section 3.2 (as tabulated in
# pypr/pysph: pysph/examples/db_exp_data.py). Z = z/a from the back wall, T = t sqrt(2g/a).
# --------------------------------------------------------------------------------------

#: Dimensionless time T for the a = 2.25 in column (height 2a).
MARTIN_MOYCE_T = np.array(
    [0.832, 1.219, 1.997, 2.547, 3.345, 4.034, 4.418, 5.091, 5.685, 6.306, 6.822, 7.439,
     8.031, 8.633, 9.237]
)
#: Dimensionless front position Z for the a = 2.25 in column.
MARTIN_MOYCE_Z = np.array(
    [1.217, 1.474, 2.292, 2.995, 4.134, 4.944, 5.881, 6.980, 7.945, 8.966, 9.986, 10.963,
     11.977, 13.005, 13.970]
)
#: Dimensionless time T for the a = 1.125 in column.
MARTIN_MOYCE_SMALL_T = np.array(
    [0.849, 1.212, 1.602, 2.283, 2.950, 3.598, 3.905, 4.592, 4.961, 5.316]
)
#: Dimensionless front position Z for the a = 1.125 in column.
MARTIN_MOYCE_SMALL_Z = np.array(
    [1.245, 1.443, 1.884, 2.689, 3.728, 4.528, 4.999, 5.841, 6.271, 6.717]
)
# Read-only so that a caller cannot silently corrupt the reference data for everyone.
for _arr in (MARTIN_MOYCE_T, MARTIN_MOYCE_Z, MARTIN_MOYCE_SMALL_T, MARTIN_MOYCE_SMALL_Z):
    _arr.flags.writeable = False
del _arr


# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------


def _out(a: np.ndarray) -> float | np.ndarray:
    """Return a float for 0-d results so scalar callers get scalars back."""
    a = np.asarray(a, dtype=float)
    return float(a) if a.ndim == 0 else a


def _check_material(tau_y: float, k: float, n: float) -> None:
    if tau_y < 0.0:
        raise ValueError(f"tau_y must be >= 0, got {tau_y}")
    if k <= 0.0:
        raise ValueError(f"k must be > 0, got {k}")
    if n <= 0.0:
        raise ValueError(f"n must be > 0, got {n}")


def _check_capped(tau_y: float, k: float, n: float, mu_reg: float) -> None:
    _check_material(tau_y, k, n)
    if mu_reg <= 0.0:
        raise ValueError(f"mu_reg must be > 0, got {mu_reg}")
    if n > 1.0:
        # For n > 1 the HB apparent viscosity has a minimum, so the cap can bite again at
        # high shear rates and the law is Newtonian-HB-Newtonian; the closed forms below
        # assume a single crossing, which holds only for shear-thinning/Bingham fluids.
        raise ValueError(f"capped solutions are implemented for 0 < n <= 1, got n = {n}")


def _driving_gradient(slope_deg: float, rho: float, g: float) -> float:
    if not 0.0 <= slope_deg <= 90.0:
        raise ValueError(f"slope_deg must be in [0, 90], got {slope_deg}")
    if rho <= 0.0 or g <= 0.0:
        raise ValueError("rho and g must be > 0")
    return rho * g * math.sin(math.radians(slope_deg))


def _capped_critical_stress(tau_y: float, k: float, n: float, mu_reg: float) -> float:
    """tau_c = mu_reg * gdot_c, with the degenerate ends handled (0 and inf)."""
    gc = capped_critical_shear_rate(tau_y, k, n, mu_reg)
    if gc == 0.0:
        return 0.0
    if math.isinf(gc):
        return math.inf
    return mu_reg * gc


# --------------------------------------------------------------------------------------
# section 0.1: constitutive law
# --------------------------------------------------------------------------------------


def hb_stress(gdot: ArrayLike, tau_y: float, k: float, n: float) -> float | np.ndarray:
    """Ideal Herschel-Bulkley shear stress ``tau_y + k gdot^n``.

    Parameters
    ----------
    gdot : array_like
        Shear rate [s^-1]. Negative values give the odd extension
        ``sign(gdot) (tau_y + k |gdot|^n)``.
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n].
    n : float
        Flow index [-].

    Returns
    -------
    float or ndarray
        Shear stress [Pa]. At ``gdot = 0`` this returns ``tau_y``, the limit from the
        yielded side (the ideal law is set-valued there).
    """
    gdot = np.asarray(gdot, dtype=float)
    mag = tau_y + k * np.abs(gdot) ** n
    return _out(np.where(gdot < 0.0, -mag, mag))


def capped_hb_stress(
    gdot: ArrayLike, tau_y: float, k: float, n: float, mu_reg: float
) -> float | np.ndarray:
    """Shear stress of the project's capped (bi-viscous) HB law, ``mu_eff gdot``.

    ``mu_eff = min(tau_y/|gdot| + k |gdot|^(n-1), mu_reg)``, and ``mu_reg`` at ``gdot = 0``.

    Parameters
    ----------
    gdot : array_like
        Shear rate [s^-1]; the sign is carried through to the stress.
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n].
    n : float
        Flow index [-].
    mu_reg : float
        Viscosity cap [Pa s].

    Returns
    -------
    float or ndarray
        Shear stress [Pa].
    """
    gdot = np.asarray(gdot, dtype=float)
    ag = np.abs(gdot)
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = tau_y / ag + k * ag ** (n - 1.0)
    mu_eff = np.where(ag > 0.0, np.minimum(mu, mu_reg), mu_reg)
    return _out(mu_eff * gdot)


def capped_critical_shear_rate(tau_y: float, k: float, n: float, mu_reg: float) -> float:
    """Shear rate ``gdot_c`` at which the HB apparent viscosity equals the cap.

    Solves ``tau_y/gdot_c + k gdot_c^(n-1) = mu_reg``. Below ``gdot_c`` the capped law is
    Newtonian with viscosity ``mu_reg``; above it, it is exact HB.

    Parameters
    ----------
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n].
    n : float
        Flow index, ``0 < n <= 1``.
    mu_reg : float
        Viscosity cap [Pa s].

    Returns
    -------
    float
        ``gdot_c`` [s^-1]. ``0.0`` if the HB viscosity never reaches the cap (Newtonian
        ``tau_y = 0, n = 1, k < mu_reg``); ``inf`` if it never drops below it
        (``n = 1, k >= mu_reg``), i.e. the capped fluid is Newtonian with ``mu_reg``.
    """
    _check_capped(tau_y, k, n, mu_reg)
    if n == 1.0:
        # Bingham: closed form, and the two degenerate cases live here.
        if k >= mu_reg:
            return math.inf
        return tau_y / (mu_reg - k)
    if tau_y == 0.0:
        return (k / mu_reg) ** (1.0 / (1.0 - n))
    # eta(gdot) falls monotonically from +inf to 0 for n < 1, so one root exists.
    # Bracket: at tau_y/mu_reg the yield term alone equals the cap (f > 0); at the upper
    # end each term is at most mu_reg/2 (f < 0). Solve in log(gdot) because gdot_c spans
    # many decades as mu_reg is swept.
    lo = tau_y / mu_reg
    hi = max(2.0 * tau_y / mu_reg, (2.0 * k / mu_reg) ** (1.0 / (1.0 - n)))

    def f(x: float) -> float:
        gd = math.exp(x)
        return tau_y / gd + k * gd ** (n - 1.0) - mu_reg

    x = brentq(f, math.log(lo), math.log(hi), xtol=1e-15, rtol=4.0 * np.finfo(float).eps,
               maxiter=200)
    return math.exp(x)


def inverse_capped_flow_curve(
    tau: ArrayLike, tau_y: float, k: float, n: float, mu_reg: float
) -> float | np.ndarray:
    """Shear rate as a function of stress for the capped HB law.

    ``gdot = tau/mu_reg`` for ``|tau| <= tau_c = mu_reg gdot_c``, otherwise
    ``((|tau| - tau_y)/k)^(1/n)``; sign-preserving. Continuous and strictly increasing.

    Parameters
    ----------
    tau : array_like
        Shear stress [Pa].
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n].
    n : float
        Flow index, ``0 < n <= 1``.
    mu_reg : float
        Viscosity cap [Pa s].

    Returns
    -------
    float or ndarray
        Shear rate [s^-1], same sign as ``tau``.
    """
    tau = np.asarray(tau, dtype=float)
    tau_c = _capped_critical_stress(tau_y, k, n, mu_reg)
    at = np.abs(tau)
    # Clip before the power so the unused branch of np.where cannot warn on negatives.
    hb = (np.maximum(at - tau_y, 0.0) / k) ** (1.0 / n)
    mag = np.where(at <= tau_c, at / mu_reg, hb)
    return _out(np.sign(tau) * mag)


# --------------------------------------------------------------------------------------
# section 1.1: ideal HB film on an incline
# --------------------------------------------------------------------------------------


def hb_film_plug_thickness(
    depth: float, slope_deg: float, tau_y: float, k: float, n: float, rho: float,
    g: float = G_EARTH,
) -> float:
    """Plug thickness ``h_p = tau_y/(rho g sin theta)`` of the ideal HB film.

    Parameters
    ----------
    depth : float
        Film depth [m]; unused (``h_p`` does not depend on it), kept so that all film
        functions share one argument list.
    slope_deg : float
        Slope angle [deg].
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n]; unused, see ``depth``.
    n : float
        Flow index [-]; unused, see ``depth``.
    rho : float
        Density [kg/m^3].
    g : float, optional
        Gravity [m/s^2].

    Returns
    -------
    float
        ``h_p`` [m] (``inf`` on a horizontal bed). The film flows only if
        ``depth > h_p``; this equals `critical_depth`.
    """
    del depth, k, n
    return critical_depth(tau_y, slope_deg, rho, g)


def hb_film_profile(
    z: ArrayLike, depth: float, slope_deg: float, tau_y: float, k: float, n: float,
    rho: float, g: float = G_EARTH,
) -> float | np.ndarray:
    """Steady velocity ``u(z)`` of a uniform ideal HB film down an incline (section 1.1).

    Parameters
    ----------
    z : array_like
        Height above the bed [m]; values outside ``[0, depth]`` are clipped, so wall
        particles below the bed get 0 and particles just above the surface get ``u_s``.
    depth : float
        Film depth ``h`` [m].
    slope_deg : float
        Slope angle [deg].
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n].
    n : float
        Flow index [-].
    rho : float
        Density [kg/m^3].
    g : float, optional
        Gravity [m/s^2].

    Returns
    -------
    float or ndarray
        Down-slope velocity [m/s]; zero everywhere if ``depth <= h_p``.
    """
    _check_material(tau_y, k, n)
    if depth <= 0.0:
        raise ValueError(f"depth must be > 0, got {depth}")
    z = np.clip(np.asarray(z, dtype=float), 0.0, depth)
    gd = _driving_gradient(slope_deg, rho, g)
    if gd == 0.0:
        return _out(np.zeros_like(z))
    h0 = max(depth - tau_y / gd, 0.0)
    p = 1.0 + 1.0 / n
    a = n / (n + 1.0) * (gd / k) ** (1.0 / n)
    s = np.maximum(h0 - z, 0.0)  # distance below the yield surface; 0 inside the plug
    return _out(a * (h0**p - s**p))


def hb_film_surface_speed(
    depth: float, slope_deg: float, tau_y: float, k: float, n: float, rho: float,
    g: float = G_EARTH,
) -> float:
    """Surface (plug) speed ``u_s = A h_0^(1+1/n)`` of the ideal HB film (section 1.1).

    Parameters
    ----------
    depth : float
        Film depth [m].
    slope_deg : float
        Slope angle [deg].
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n].
    n : float
        Flow index [-].
    rho : float
        Density [kg/m^3].
    g : float, optional
        Gravity [m/s^2].

    Returns
    -------
    float
        ``u_s`` [m/s].
    """
    return float(hb_film_profile(depth, depth, slope_deg, tau_y, k, n, rho, g))


# --------------------------------------------------------------------------------------
# section 1.4: capped (regularised) film
# --------------------------------------------------------------------------------------


def capped_film_profile(
    z: ArrayLike, depth: float, slope_deg: float, tau_y: float, k: float, n: float,
    mu_reg: float, rho: float, g: float = G_EARTH,
) -> float | np.ndarray:
    """Exact steady film profile of the capped HB law (section 1.4).

    ``u(z) = int_0^z gdot(rho g sin(theta) (depth - z')) dz'`` with ``gdot(tau)`` from
    `inverse_capped_flow_curve`. Both branches of the law integrate in closed form: the
    HB part near the bed has the ideal-HB antiderivative (same ``h_0``), and above
    ``z_c = depth - tau_c/G_d`` the fluid is Newtonian with ``mu_reg`` (a parabola), so no
    quadrature error enters the reference.

    Parameters
    ----------
    z : array_like
        Height above the bed [m]; clipped to ``[0, depth]``.
    depth : float
        Film depth [m].
    slope_deg : float
        Slope angle [deg].
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n].
    n : float
        Flow index, ``0 < n <= 1``.
    mu_reg : float
        Viscosity cap [Pa s].
    rho : float
        Density [kg/m^3].
    g : float, optional
        Gravity [m/s^2].

    Returns
    -------
    float or ndarray
        Down-slope velocity [m/s]. Never exactly zero for a sloping bed: a layer that the
        ideal law holds static creeps at `creep_speed`.
    """
    _check_capped(tau_y, k, n, mu_reg)
    if depth <= 0.0:
        raise ValueError(f"depth must be > 0, got {depth}")
    z = np.clip(np.asarray(z, dtype=float), 0.0, depth)
    gd = _driving_gradient(slope_deg, rho, g)
    if gd == 0.0:
        return _out(np.zeros_like(z))
    tau_c = _capped_critical_stress(tau_y, k, n, mu_reg)
    z_c = depth - tau_c / gd  # -inf when the fluid is Newtonian throughout

    def newtonian(z_lo: float, zz: np.ndarray) -> np.ndarray:
        # int_{z_lo}^{z} G (h - z')/mu dz'
        return gd / (2.0 * mu_reg) * ((depth - z_lo) ** 2 - (depth - zz) ** 2)

    if z_c <= 0.0:
        # Bed stress below tau_c: the whole layer is on the Newtonian branch.
        return _out(newtonian(0.0, z))

    # z_c > 0 implies depth > tau_c/G > tau_y/G, so h0 > 0 and (h0 - z) > 0 on [0, z_c].
    h0 = depth - tau_y / gd
    p = 1.0 + 1.0 / n
    a = n / (n + 1.0) * (gd / k) ** (1.0 / n)
    zh = np.minimum(z, z_c)
    u_hb = a * (h0**p - (h0 - zh) ** p)
    u = np.where(z > z_c, u_hb + newtonian(z_c, np.maximum(z, z_c)), u_hb)
    return _out(u)


def capped_film_surface_speed(
    depth: float, slope_deg: float, tau_y: float, k: float, n: float, mu_reg: float,
    rho: float, g: float = G_EARTH,
) -> float:
    """Free-surface speed of the capped-HB film (section 1.4 table).

    Parameters
    ----------
    depth : float
        Film depth [m].
    slope_deg : float
        Slope angle [deg].
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n].
    n : float
        Flow index, ``0 < n <= 1``.
    mu_reg : float
        Viscosity cap [Pa s].
    rho : float
        Density [kg/m^3].
    g : float, optional
        Gravity [m/s^2].

    Returns
    -------
    float
        ``u(depth)`` [m/s].
    """
    return float(capped_film_profile(depth, depth, slope_deg, tau_y, k, n, mu_reg, rho, g))


# --------------------------------------------------------------------------------------
# section 1.2: ideal HB plane Poiseuille
# --------------------------------------------------------------------------------------


def _check_channel(half_width: float, G: float) -> None:
    if half_width <= 0.0:
        raise ValueError(f"half_width must be > 0, got {half_width}")
    if G < 0.0:
        # Flow direction is fixed by convention (G = -dp/dx > 0); flip u for reversed flow.
        raise ValueError(f"G must be >= 0, got {G}")


def hb_poiseuille_plug_half_width(
    half_width: float, G: float, tau_y: float, k: float, n: float
) -> float:
    """Half-width ``y_0 = tau_y/G`` of the central plug in HB Poiseuille flow (section 1.2).

    Parameters
    ----------
    half_width : float
        Channel half-width ``H`` [m]; unused (``y_0`` does not depend on it), kept so that
        all channel functions share one argument list.
    G : float
        Driving gradient ``-dp/dx`` or ``rho f`` [Pa/m].
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n]; unused, see ``half_width``.
    n : float
        Flow index [-]; unused, see ``half_width``.

    Returns
    -------
    float
        ``y_0`` [m] (``inf`` for ``G = 0``). No flow if ``y_0 >= half_width``.
    """
    del k, n
    _check_channel(half_width, G)
    if G == 0.0:
        return math.inf if tau_y > 0.0 else 0.0
    return tau_y / G


def hb_poiseuille_profile(
    y: ArrayLike, half_width: float, G: float, tau_y: float, k: float, n: float
) -> float | np.ndarray:
    """Steady ideal-HB plane Poiseuille profile ``u(y)`` (section 1.2).

    Parameters
    ----------
    y : array_like
        Distance from the centre line [m] (either sign); ``|y| > half_width`` is clipped
        to the wall value 0.
    half_width : float
        Half the gap, ``H`` [m]; plates at ``y = +-H``.
    G : float
        Driving gradient ``-dp/dx`` or ``rho f`` [Pa/m], ``>= 0``.
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n].
    n : float
        Flow index [-].

    Returns
    -------
    float or ndarray
        Velocity along the channel [m/s]; zero if ``y_0 >= H``.
    """
    _check_material(tau_y, k, n)
    y0 = hb_poiseuille_plug_half_width(half_width, G, tau_y, k, n)
    ay = np.minimum(np.abs(np.asarray(y, dtype=float)), half_width)
    if y0 >= half_width:
        return _out(np.zeros_like(ay))
    p = 1.0 + 1.0 / n
    a = n / (n + 1.0) * (G / k) ** (1.0 / n)
    s = np.maximum(ay - y0, 0.0)  # distance outside the plug; 0 inside it
    return _out(a * ((half_width - y0) ** p - s**p))


def hb_poiseuille_plug_speed(
    half_width: float, G: float, tau_y: float, k: float, n: float
) -> float:
    """Plug (centre-line) speed ``u_p = A (H - y_0)^(1+1/n)`` of HB Poiseuille flow.

    Parameters
    ----------
    half_width : float
        Channel half-width [m].
    G : float
        Driving gradient [Pa/m].
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n].
    n : float
        Flow index [-].

    Returns
    -------
    float
        ``u_p`` [m/s].
    """
    return float(hb_poiseuille_profile(0.0, half_width, G, tau_y, k, n))


def capped_poiseuille_profile(
    y: ArrayLike, half_width: float, G: float, tau_y: float, k: float, n: float,
    mu_reg: float,
) -> float | np.ndarray:
    """Exact steady plane Poiseuille profile of the capped HB law (section 1.4).

    ``u(y) = int_|y|^H gdot(G y') dy'``. Near the walls (``|y| >= y_c = tau_c/G``) the
    fluid is on the HB branch and the ideal antiderivative applies; inside ``y_c`` it is
    Newtonian with ``mu_reg`` (the "pseudo-plug"), a shallow parabola.

    Parameters
    ----------
    y : array_like
        Distance from the centre line [m]; ``|y| > half_width`` is clipped to the wall.
    half_width : float
        Half the gap [m].
    G : float
        Driving gradient [Pa/m], ``>= 0``.
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n].
    n : float
        Flow index, ``0 < n <= 1``.
    mu_reg : float
        Viscosity cap [Pa s].

    Returns
    -------
    float or ndarray
        Velocity [m/s].
    """
    _check_capped(tau_y, k, n, mu_reg)
    _check_channel(half_width, G)
    ay = np.minimum(np.abs(np.asarray(y, dtype=float)), half_width)
    if G == 0.0:
        return _out(np.zeros_like(ay))
    tau_c = _capped_critical_stress(tau_y, k, n, mu_reg)
    y_c = tau_c / G
    H = half_width

    def newtonian(y_hi: float, yy: np.ndarray) -> np.ndarray:
        # int_{y}^{y_hi} G y'/mu dy'
        return G / (2.0 * mu_reg) * (y_hi**2 - yy**2)

    if y_c >= H:
        # Wall stress below tau_c: Newtonian with mu_reg across the whole gap.
        return _out(newtonian(H, ay))

    y0 = tau_y / G  # < y_c < H
    p = 1.0 + 1.0 / n
    a = n / (n + 1.0) * (G / k) ** (1.0 / n)
    yh = np.maximum(ay, y_c)
    u_hb = a * ((H - y0) ** p - (yh - y0) ** p)
    u = np.where(ay < y_c, u_hb + newtonian(y_c, np.minimum(ay, y_c)), u_hb)
    return _out(u)


def capped_poiseuille_centre_speed(
    half_width: float, G: float, tau_y: float, k: float, n: float, mu_reg: float
) -> float:
    """Centre-line speed ``u(0)`` of capped-HB plane Poiseuille flow.

    Parameters
    ----------
    half_width : float
        Channel half-width [m].
    G : float
        Driving gradient [Pa/m].
    tau_y : float
        Yield stress [Pa].
    k : float
        Consistency [Pa s^n].
    n : float
        Flow index, ``0 < n <= 1``.
    mu_reg : float
        Viscosity cap [Pa s].

    Returns
    -------
    float
        ``u(0)`` [m/s].
    """
    return float(capped_poiseuille_profile(0.0, half_width, G, tau_y, k, n, mu_reg))


# --------------------------------------------------------------------------------------
# sections 1.4 and 2.1: creep and stopping
# --------------------------------------------------------------------------------------


def creep_speed(
    depth: float, slope_deg: float, mu_reg: float, rho: float, g: float = G_EARTH
) -> float:
    """Surface speed of a layer that creeps as a Newtonian fluid of viscosity ``mu_reg``.

    ``rho g sin(theta) h^2/(2 mu_reg)`` (section 1.4): the exact capped-model speed of a
    layer the ideal law holds static, provided the bed stress stays below ``tau_c``.

    Parameters
    ----------
    depth : float
        Layer depth [m].
    slope_deg : float
        Slope angle [deg].
    mu_reg : float
        Viscosity cap [Pa s].
    rho : float
        Density [kg/m^3].
    g : float, optional
        Gravity [m/s^2].

    Returns
    -------
    float
        Creep speed [m/s].
    """
    if mu_reg <= 0.0:
        raise ValueError(f"mu_reg must be > 0, got {mu_reg}")
    return _driving_gradient(slope_deg, rho, g) * depth**2 / (2.0 * mu_reg)


def critical_depth(tau_y: float, slope_deg: float, rho: float, g: float = G_EARTH) -> float:
    """Critical depth ``h_s = tau_y/(rho g sin theta)`` of an infinite layer (section 2.1).

    Parameters
    ----------
    tau_y : float
        Yield stress [Pa].
    slope_deg : float
        Slope angle [deg].
    rho : float
        Density [kg/m^3].
    g : float, optional
        Gravity [m/s^2].

    Returns
    -------
    float
        ``h_s`` [m]; ``inf`` on a horizontal bed with ``tau_y > 0``.
    """
    if tau_y < 0.0:
        raise ValueError(f"tau_y must be >= 0, got {tau_y}")
    gd = _driving_gradient(slope_deg, rho, g)
    if gd == 0.0:
        return math.inf if tau_y > 0.0 else 0.0
    return tau_y / gd


def static_yield_number(
    tau_y: float, depth: float, slope_deg: float, rho: float, g: float = G_EARTH
) -> float:
    """Static yield number ``G_s = tau_y/(rho g h sin theta)`` (section 2.1).

    Parameters
    ----------
    tau_y : float
        Yield stress [Pa].
    depth : float
        Layer depth [m].
    slope_deg : float
        Slope angle [deg].
    rho : float
        Density [kg/m^3].
    g : float, optional
        Gravity [m/s^2].

    Returns
    -------
    float
        ``G_s`` [-]; the layer is static for ``G_s >= 1``.
    """
    if depth <= 0.0:
        raise ValueError(f"depth must be > 0, got {depth}")
    return critical_depth(tau_y, slope_deg, rho, g) / depth


# --------------------------------------------------------------------------------------
# section 1.5: transient Newtonian channel flows (Morris, Fox & Zhu 1997)
# --------------------------------------------------------------------------------------


def morris_poiseuille(
    y: ArrayLike, t: ArrayLike, L: float, nu: float, F: float, n_terms: int = 200
) -> float | np.ndarray:
    """Start-up Newtonian Poiseuille flow between plates at ``y = 0`` and ``y = L``.

    ``u = F/(2 nu) y (L - y) - sum_m 4 F L^2/(nu pi^3 (2m+1)^3) sin((2m+1) pi y/L)
    exp(-(2m+1)^2 pi^2 nu t/L^2)`` (section 1.5), from rest at ``t = 0``.

    Parameters
    ----------
    y : array_like
        Cross-channel coordinate [m], ``0 <= y <= L``.
    t : array_like
        Time since start [s], ``>= 0``; broadcast against ``y``.
    L : float
        Channel width [m].
    nu : float
        Kinematic viscosity [m^2/s].
    F : float
        Body force per unit mass along the channel [m/s^2].
    n_terms : int, optional
        Number of odd modes kept. Terms fall off as ``(2m+1)^-3``, so at ``t = 0`` the
        truncation error is about ``F L^2/(2 pi^3 nu n_terms^2)`` (~1e-6 of ``u_max`` for
        200); for ``t > 0`` the exponentials make it negligible.

    Returns
    -------
    float or ndarray
        Velocity [m/s].
    """
    y, t = np.broadcast_arrays(np.asarray(y, dtype=float), np.asarray(t, dtype=float))
    if np.any(t < 0.0):
        raise ValueError("t must be >= 0")
    odd = 2.0 * np.arange(n_terms) + 1.0
    yy = y[..., None]
    tt = t[..., None]
    series = (
        4.0 * F * L**2 / (nu * np.pi**3 * odd**3)
        * np.sin(odd * np.pi * yy / L)
        * np.exp(-(odd**2) * np.pi**2 * nu * tt / L**2)
    ).sum(axis=-1)
    return _out(F / (2.0 * nu) * y * (L - y) - series)


def morris_couette(
    y: ArrayLike, t: ArrayLike, L: float, nu: float, V0: float, n_terms: int = 200
) -> float | np.ndarray:
    """Start-up Newtonian Couette flow: plate at ``y = 0`` fixed, plate at ``y = L`` moving.

    ``u = V0 y/L + sum_{m>=1} 2 V0/(m pi) (-1)^m sin(m pi y/L) exp(-m^2 pi^2 nu t/L^2)``
    (section 1.5), impulsively started at ``t = 0``.

    Parameters
    ----------
    y : array_like
        Cross-channel coordinate [m], ``0 <= y <= L``.
    t : array_like
        Time since start [s], ``>= 0``; broadcast against ``y``.
    L : float
        Gap [m].
    nu : float
        Kinematic viscosity [m^2/s].
    V0 : float
        Speed of the upper plate [m/s].
    n_terms : int, optional
        Number of modes kept. At ``t = 0`` the series converges only like ``1/m``
        (Gibbs behaviour near ``y = L``), so the initial condition is reproduced to about
        ``V0/(pi n_terms)`` in the interior; for ``t > 0`` convergence is exponential.

    Returns
    -------
    float or ndarray
        Velocity [m/s].
    """
    y, t = np.broadcast_arrays(np.asarray(y, dtype=float), np.asarray(t, dtype=float))
    if np.any(t < 0.0):
        raise ValueError("t must be >= 0")
    m = np.arange(1, n_terms + 1, dtype=float)
    sign = np.where(m % 2 == 0, 1.0, -1.0)
    yy = y[..., None]
    tt = t[..., None]
    series = (
        2.0 * V0 / (m * np.pi) * sign
        * np.sin(m * np.pi * yy / L)
        * np.exp(-(m**2) * np.pi**2 * nu * tt / L**2)
    ).sum(axis=-1)
    return _out(V0 * y / L + series)


# --------------------------------------------------------------------------------------
# section 3.2: Martin & Moyce
# --------------------------------------------------------------------------------------


def martin_moyce_front(T: ArrayLike) -> float | np.ndarray:
    """Martin & Moyce (1952) front position ``Z(T)``, a = 2.25 in series, interpolated.

    Parameters
    ----------
    T : array_like
        Dimensionless time ``t sqrt(2 g/a)``, within the tabulated range
        ``[0.832, 9.237]``.

    Returns
    -------
    float or ndarray
        Dimensionless front position ``Z = z/a`` from the back wall (piecewise linear
        between the measured points).

    Raises
    ------
    ValueError
        If any ``T`` lies outside the tabulated range; extrapolating measured data is
        left to the caller on purpose.
    """
    T = np.asarray(T, dtype=float)
    lo, hi = MARTIN_MOYCE_T[0], MARTIN_MOYCE_T[-1]
    if np.any(~((T >= lo) & (T <= hi))):  # also rejects NaN
        raise ValueError(f"T outside the tabulated Martin & Moyce range [{lo}, {hi}]")
    return _out(np.interp(T, MARTIN_MOYCE_T, MARTIN_MOYCE_Z))
