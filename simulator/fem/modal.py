"""Natural frequencies and mass-normalised mode shapes of an assembled beam.

Solves the generalised eigenproblem ``K φ = ω² M φ`` for the lowest modes, with ``φᵀ M φ = 1``.

References
----------
.. [1] Clough, R. W., Penzien, J. (2003). *Dynamics of Structures*, 3rd ed., ch. 11–12.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from simulator.fem.assembly import BeamModel

__all__ = ["Modes", "modes"]

_DENSE_LIMIT = 400
"""Up to this many DOFs a dense solver is faster and more robust than shift-invert Lanczos."""


@dataclass(frozen=True)
class Modes:
    """Lowest modes of a beam.

    Attributes
    ----------
    omega_rad_s
        Circular frequencies, rad/s, shape (n_modes,), increasing.
    shapes
        Mass-normalised mode shapes over the free DOFs, shape (n_dof, n_modes).
    """

    omega_rad_s: NDArray[np.float64]
    shapes: NDArray[np.float64]

    @property
    def freqs_hz(self) -> NDArray[np.float64]:
        """Natural frequencies, Hz."""
        return self.omega_rad_s / (2.0 * np.pi)


def modes(model: BeamModel, n_modes: int) -> Modes:
    """The lowest ``n_modes`` modes of ``model`` (all of them if it has fewer DOFs).

    Mode shapes are signed so that their largest displacement entry is positive.
    """
    n = model.n_dof
    k = min(n_modes, n)
    if n <= _DENSE_LIMIT or k >= n - 1:
        w2, phi = sla.eigh(model.K.toarray(), model.M.toarray(), subset_by_index=[0, k - 1])
    else:
        # a fixed starting vector: ARPACK's own random one made the modes, and every response built on
        # them, differ between runs at round-off (1e-8 of the peak acceleration on a 300-element viaduct)
        v0 = np.random.default_rng(0).standard_normal(n)
        w2, phi = spla.eigsh(model.K.tocsc(), k=k, M=model.M.tocsc(), sigma=0.0, which="LM", v0=v0)
        order = np.argsort(w2)
        w2, phi = w2[order], phi[:, order]
        norms = np.sqrt(np.einsum("ij,ij->j", phi, model.M @ phi))
        phi = phi / norms
    sign = np.sign(phi[np.argmax(np.abs(phi), axis=0), np.arange(k)])
    phi = phi * np.where(sign == 0, 1.0, sign)
    return Modes(omega_rad_s=np.sqrt(np.maximum(w2, 0.0)), shapes=np.ascontiguousarray(phi))
