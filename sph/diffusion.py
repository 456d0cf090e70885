"""The density diffusion's pair bracket (`numerics.density_diffusion_scheme`), once.

Pass B (`sph.equations.force_pass`) adds, for a fluid ``i`` and a fluid neighbour ``j``
of its own phase, ``-2 delta h c0 psi_ij F_ij V_j`` to the density rate (``grad W_ij =
F_ij (r_i - r_j)``, ``F_ij < 0``), a Laplacian of the density that damps its noise. The
bracket ``psi_ij`` is what the scheme takes off the density difference so that a smooth
density field the flow needs is not diffused away; ``dx, dz`` are ``r_i - r_j``:

* `fourtakas_bracket` (``fourtakas``, the default; Fourtakas et al. 2019): ``rho_j -
  rho_i - rho^H_ji`` with the hydrostatic difference ``rho^H_ji = rho_i g . (r_j - r_i) /
  c_i^2`` (``c_i^2 = dp/drho`` of the Tait law at ``rho_i``; the full gravity vector). It
  cancels the density gradient of a fluid at rest, and only that one: any other smooth
  gradient (a flow's dynamic pressure, the normal stresses, a layer parallel to a slope,
  whose pressure varies with the depth below its surface, not along g) is diffused, at
  first order where the kernel is cut by a free surface or a wall.
* `antuono_bracket` (``antuono``; Antuono et al. 2010, the delta-SPH of Antuono,
  Colagrossi & Marrone 2012): ``rho_j - rho_i - (<grad rho>_i + <grad rho>_j)/2 . (r_j -
  r_i)`` with the renormalised density gradients of `sph.equations.density_gradient_pass`.
  It cancels every linear density field, whatever its cause and direction, so only the
  noise (second and higher differences) is diffused; it costs one more neighbour loop
  per force evaluation.
"""
from ._jit import formula


@formula
def fourtakas_bracket(ri, rj, ici2, gx, gz, dx, dz):
    """``rho_j - rho_i - rho_i g . (r_j - r_i) / c_i^2`` (``ici2 = 1/c_i^2``)."""
    return rj - ri + ri * (gx * dx + gz * dz) * ici2


@formula
def antuono_bracket(ri, rj, gxi, gzi, gxj, gzj, dx, dz):
    """``rho_j - rho_i - (g_i + g_j)/2 . (r_j - r_i)``, ``g`` the density gradients."""
    return rj - ri + 0.5 * ((gxi + gxj) * dx + (gzi + gzj) * dz)
