"""Assemble the coupled train–bridge problem, start it in static equilibrium and march it in time.

Two formulations of the same equations (see :mod:`simulator.interaction.kernel`):

``"fe"``     every finite-element DOF of the bridge; ``K̂`` factorised once (banded Cholesky).
``"modal"``  the first ``n_modes`` mass-normalised modes; the accuracy trade-off is the truncation of
             the higher modes (displacements converge fastest, then rotations, then accelerations; keep
             modes up to at least 1.5–2 × the highest frequency of interest).

The vehicles start in static equilibrium on the deflected bridge and the track (a sparse saddle-point
solve of the static equations with the same constraint), so no artificial transient is started by the
first step.

Two couplings of the bridge and the vehicles at every step:

``"direct"``     the constraint enforced exactly by Lagrange multipliers through a Schur complement on the
                 contact forces (:mod:`simulator.interaction.kernel`, Neves, Azevedo & Calçada 2012).
``"iterative"``  bridge and vehicles solved apart and iterated on the contact forces to a tolerance
                 (:mod:`simulator.interaction.iterative`, the iterative method of Calçada 1995 in Jorge et al.
                 2014); a step that does not converge raises :class:`CouplingNotConverged`.

Both start from the same static equilibrium.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Literal, TypeVar

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from simulator.bridge import Bridge
from simulator.fem.assembly import BANDWIDTH, to_band
from simulator.fem.banded import pair_sweeps
from simulator.fem.modal import modes as compute_modes
from simulator.integrators import Integrator, newmark
from simulator.interaction.iterative import (
    CouplingNotConverged,
    IterativeOperators,
    IterativeOutput,
    iterative_operators,
    march_fe_iterative,
    march_modal_iterative,
)
from simulator.interaction.kernel import march_fe, march_modal
from simulator.interaction.operands import (
    BridgeOperators,
    FEOperators,
    FEPoints,
    KernelState,
    ModalOperators,
    ModalPoints,
    Points,
    Scheme,
    StepRows,
    VehicleOperators,
    check_block,
    check_bridge,
    check_fixed,
)
from simulator.interaction.vehicle_set import VehicleSet

__all__ = ["BridgePoint", "Coupling", "CouplingNotConverged", "Formulation", "MarchState", "Marcher", "Response",
           "SolverInput", "initial_state", "march", "prepare", "solve"]

Formulation = Literal["fe", "modal"]
Coupling = Literal["direct", "iterative"]
COUPLINGS: tuple[Coupling, ...] = ("direct", "iterative")
ITERATION_TOL = 1e-10
"""Default relative change of the contact forces that ends a step of the iterative coupling."""
MAX_ITERATIONS = 50
"""Default most bridge–vehicle solves of a step of the iterative coupling."""
PointQuantity = Literal["displacement", "velocity", "acceleration", "rotation"]
BridgePoint = tuple[float, PointQuantity]
_Field = TypeVar("_Field", NDArray[np.float64] | None, NDArray[np.float64] | float | None,
                 NDArray[np.float64] | float)
"""The types of the per-step fields of :class:`SolverInput` (an array, or a constant or ``None``)."""

_KIND = {"displacement": (0, 0), "velocity": (1, 0), "acceleration": (2, 0), "rotation": (0, 1)}


@dataclass(frozen=True)
class SolverInput:
    """What :func:`solve` needs besides the bridge and vehicles: the motion on the integration grid.

    Attributes
    ----------
    x_lead_m
        First axle's position from the bridge start at every step, shape (nt,), m.
    dt_s
        Integration step, s.
    track_z_m, track_slope, track_curvature_1_m
        Track elevation (m), slope and curvature (1/m) under every axle at every step, shape
        (nt, n_axles); ``None`` = smooth.
    speed_mps, acceleration_mps2
        Train speed at every step (default from ``x_lead_m`` by finite differences) and acceleration.
    abutment_transition_m
        Length over which the rigid track beyond an abutment on a spring follows the bridge end's settlement
        (smoothstep; 0: a step at the abutment), m.
    """

    x_lead_m: NDArray[np.float64]
    dt_s: float
    track_z_m: NDArray[np.float64] | None = None
    track_slope: NDArray[np.float64] | None = None
    track_curvature_1_m: NDArray[np.float64] | None = None
    speed_mps: NDArray[np.float64] | float | None = None
    acceleration_mps2: NDArray[np.float64] | float = 0.0
    abutment_transition_m: float = 0.0


@dataclass(frozen=True)
class Response:
    """Time histories on the integration grid.

    Attributes
    ----------
    t_s
        Times, shape (nt,), s (t = 0 is the first sample).
    bridge
        Bridge point responses, shape (nt, n_points), in the points' units.
    q, qdd
        Vehicle DOF displacements (m, rad) and accelerations (m/s², rad/s²), shape (nt, m).
    contact_force_n
        Force of the rail on every axle, upward, shape (nt, n_axles), N (static value: the axle load).
    axle_x_m
        Position of every axle from the bridge start, shape (nt, n_axles), m.
    energy_j
        Mechanical energy (bridge + vehicles, gravity potential included) when asked for, else zeros.
    iterations
        Bridge–vehicle solves of every step, shape (nt,), int64: the iterative coupling's count (0 for the first
        sample of a pass, which is not stepped); zeros for the direct coupling.
    """

    t_s: NDArray[np.float64]
    bridge: NDArray[np.float64]
    q: NDArray[np.float64]
    qdd: NDArray[np.float64]
    contact_force_n: NDArray[np.float64]
    axle_x_m: NDArray[np.float64]
    energy_j: NDArray[np.float64]
    iterations: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))


@lru_cache(maxsize=16)
def _fe_operators(bridge: Bridge, dt_s: float, integ: Integrator) -> FEOperators:
    """Diagonal-major band-stored M and K, the pair sweeps of the banded Cholesky factor of K̂ (inverse diagonal),
    K̂⁻¹ = G and the column range ``[lo, hi)`` of each row's non-zero entries (cached)."""
    m = bridge.model
    c0, c1 = integ.c0(dt_s), integ.c1(dt_s)
    a, b = bridge.rayleigh_a, bridge.rayleigh_b
    Kh = (c0 + (1 + integ.alpha) * c1 * a) * m.M + (1 + integ.alpha) * (1 + c1 * b) * m.K
    p = BANDWIDTH
    full = to_band(Kh, p)
    n = m.n_dof
    lower = np.zeros((p + 1, n))
    for k in range(p + 1):
        lower[k, : n - k] = full[k:, p - k] if k else full[:, p]
    cb = sla.cholesky_banded(lower, lower=True)
    Lc = np.zeros((n, p + 1))
    for k in range(p + 1):
        Lc[k:, k] = cb[k, : n - k]
    Lc[:, 0] = 1.0 / Lc[:, 0]  # the kernel multiplies by the inverse diagonal (no division in the recursion)
    G = sla.cho_solve_banded((cb, True), np.eye(n))
    nz = G != 0.0  # exact zeros between spans in series (block-diagonal K̂): the kernel skips them
    lo = np.argmax(nz, axis=1).astype(np.int64)
    hi = (n - np.argmax(nz[:, ::-1], axis=1)).astype(np.int64)
    sw = pair_sweeps(Lc)
    ops = FEOperators(M_band=np.ascontiguousarray(to_band(m.M, p).T), K_band=np.ascontiguousarray(to_band(m.K, p).T),
                      rows_fwd=sw.rows_fwd, pairs_fwd=sw.pairs_fwd, rows_bwd=sw.rows_bwd, pairs_bwd=sw.pairs_bwd,
                      G=np.ascontiguousarray(G), g_lo=lo, g_hi=hi, rayleigh_a=float(a), rayleigh_b=float(b))
    check_bridge(ops, _scheme(integ, dt_s, energy=False))
    return ops


def _scheme(integ: Integrator, dt_s: float, *, energy: bool) -> Scheme:
    return Scheme(dt_s=float(dt_s), beta=float(integ.beta), gamma=float(integ.gamma), alpha=float(integ.alpha),
                  energy=bool(energy))


@lru_cache(maxsize=16)
def _modal_basis(bridge: Bridge, k: int) -> tuple[NDArray, NDArray]:
    """The first ``k`` mass-normalised mode shapes and circular frequencies (cached per bridge)."""
    md = bridge.modes if k <= bridge.modes.omega_rad_s.size else compute_modes(bridge.model, k)
    return np.ascontiguousarray(md.shapes[:, :k]), md.omega_rad_s[:k].copy()


def _rows(bridge: Bridge, x: NDArray[np.float64], derivs: tuple[int, ...] = (0,), transition_m: float = 0.0
          ) -> tuple[NDArray[np.int64], tuple[NDArray[np.float64], ...]]:
    idx, vals = bridge.model.rows_multi(x.ravel(), derivs, transition_m)
    shape = (*x.shape, idx.shape[1])
    return np.ascontiguousarray(idx.reshape(shape)), tuple(np.ascontiguousarray(v.reshape(shape)) for v in vals)


def _sparse_rows(idx: NDArray[np.int64], val: NDArray[np.float64], n: int) -> sp.csr_matrix:
    r = np.repeat(np.arange(idx.shape[0]), idx.shape[1])
    return sp.csr_matrix((val.ravel(), (r, idx.ravel())), shape=(idx.shape[0], n))


@lru_cache(maxsize=32)
def _static_factor(bridge: Bridge) -> NDArray[np.float64]:
    """Banded Cholesky factor (scipy lower form) of the static stiffness K (cached per bridge)."""
    p = BANDWIDTH
    full = to_band(bridge.model.K, p)
    n = full.shape[0]
    lower = np.zeros((p + 1, n))
    for k in range(p + 1):
        lower[k, : n - k] = full[k:, p - k] if k else full[:, p]
    return np.asarray(sla.cholesky_banded(lower, lower=True))


def _static_fe(bridge: Bridge, vs: VehicleSet, cN: sp.csr_matrix, fN: sp.csr_matrix, h0: NDArray[np.float64]
               ) -> tuple[NDArray, NDArray, NDArray]:
    """Static equilibrium by condensing the bridge to its compliance at the contacts.

    ``u = u_f − K⁻¹ Nᵀ λ`` with ``u_f = K⁻¹ f``; then ``[[K_v, −Bᵀ], [B, N K⁻¹ Nᵀ]] [q; λ] = [g; h + N u_f]``
    (small and dense; ``K_v`` alone may be singular, e.g. a sprung mass on a massless contact point).
    """
    cb = _static_factor(bridge)
    n, m, nc = bridge.model.n_dof, vs.n_dof, cN.shape[0]
    u_f = sla.cho_solve_banded((cb, True), -(fN.T @ vs.force_loads_n)) if vs.force_loads_n.size else np.zeros(n)
    if nc == 0:
        q = np.linalg.lstsq(vs.K, vs.gravity_n, rcond=None)[0] if m else np.zeros(0)
        return u_f, q, np.zeros(0)
    KiNt = sla.cho_solve_banded((cb, True), cN.T.toarray())  # (n, nc)
    A = np.zeros((m + nc, m + nc))
    A[:m, :m] = vs.K
    for j, d in enumerate(vs.contact_dofs):
        A[d, m + j] = -1.0
        A[m + j, d] = 1.0
    A[m:, m:] = cN @ KiNt
    x = np.linalg.solve(A, np.concatenate([vs.gravity_n, h0 + cN @ u_f]))
    q, lam = x[:m], x[m:]
    return u_f - KiNt @ lam, q, lam


def _static_modal(om2: NDArray, vs: VehicleSet, rc: NDArray, rf: NDArray, h0: NDArray
                  ) -> tuple[NDArray, NDArray, NDArray]:
    nm, m, nc = om2.size, vs.n_dof, rc.shape[0]
    A = np.zeros((nm + m + nc, nm + m + nc))
    A[:nm, :nm] = np.diag(om2)
    A[nm:nm + m, nm:nm + m] = vs.K
    A[:nm, nm + m:] = rc.T
    A[nm + m:, :nm] = rc
    for j, d in enumerate(vs.contact_dofs):
        A[nm + d, nm + m + j] = -1.0
        A[nm + m + j, nm + d] = -1.0
    rhs = np.concatenate([-(rf.T @ vs.force_loads_n), vs.gravity_n, -h0])
    x = np.linalg.solve(A, rhs)
    return x[:nm], x[nm:nm + m], x[nm + m:]


def _contact_rates(vs: VehicleSet, u0: NDArray, cidx: NDArray, cval1: NDArray, cval2: NDArray, xd: NDArray,
                   xdd: NDArray, hd: NDArray, hdd: NDArray) -> tuple[NDArray, NDArray]:
    """Initial vehicle velocities and accelerations: zero, except the contact DOFs, which move with the rail from
    the first step (``q̇_c = ẋ(N′u + z′)``, ``q̈_c = ẋ²N″u + ẍN′u + ẋ²z″ + ẍz′`` on a bridge at rest in its
    static state) — starting them at rest on a sloped or curved rail would hit a rigid wheelset."""
    qd = np.zeros(vs.n_dof)
    qdd = np.zeros(vs.n_dof)
    for j, d in enumerate(vs.contact_dofs):
        s1 = float(cval1[0, j] @ u0[cidx[0, j]])
        s2 = float(cval2[0, j] @ u0[cidx[0, j]])
        qd[d] = xd[0] * s1 + hd[0, j]
        qdd[d] = xd[0] ** 2 * s2 + xdd[0] * s1 + hdd[0, j]
    return qd, qdd


@dataclass(frozen=True)
class Marcher:
    """What stays fixed over a pass: operators, factorisations and output rows (made once by :func:`prepare`).

    ``bridge_ops`` holds, for ``"fe"``, the band-stored ``M`` and ``K``, the Cholesky sweeps of ``K̂``, ``G = K̂⁻¹``
    and its non-zero column ranges; for ``"modal"``, ``Φ``, ``ω²`` and the modal damping. ``point_rows`` holds
    the output rows of ``points`` (FE interpolation rows, or their projection on the modes) and their kinds.
    ``scheme`` holds the time step, the integrator's parameters and the energy flag. All are the kernels' named
    inputs (:mod:`simulator.interaction.operands`), checked once here. ``coupling`` selects the direct or the
    iterative kernels; ``iterative_ops`` (the vehicles split at the contacts), ``iteration_tol`` and
    ``max_iterations`` serve the iterative ones.
    """

    bridge: Bridge
    vehicles: VehicleSet
    formulation: Formulation
    integrator: Integrator
    dt_s: float
    energy: bool
    abutment_transition_m: float
    vehicle_ops: VehicleOperators
    bridge_ops: BridgeOperators
    point_rows: Points
    scheme: Scheme
    coupling: Coupling = "direct"
    iterative_ops: IterativeOperators | None = None
    iteration_tol: float = ITERATION_TOL
    max_iterations: int = MAX_ITERATIONS


@dataclass(frozen=True)
class MarchState:
    """State carried from one block of steps to the next.

    Attributes
    ----------
    steps_out
        Steps output so far (0: nothing marched yet, the state is the start of the pass).
    bridge
        Bridge displacement, velocity and acceleration: FE DOFs (m, rad and their rates) or modal coordinates.
    q, qd, qdd
        Vehicle DOF displacements, velocities and accelerations.
    lam
        Contact forces of the last step (Lagrange multipliers), N.
    last_rows
        The last step's kernel rows (contact and force interpolation rows, track terms, speed), prepended to
        the next block: the HHT-α terms of a step read the previous step's rows. ``None`` before the first block.
    """

    steps_out: int
    bridge: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    lam: NDArray[np.float64]
    last_rows: StepRows | None = None


def prepare(
    bridge: Bridge,
    vehicles: VehicleSet,
    *,
    dt_s: float,
    points: tuple[BridgePoint, ...] = (),
    formulation: Formulation = "fe",
    n_modes: int | None = None,
    integrator: Integrator | None = None,
    energy: bool = False,
    abutment_transition_m: float = 0.0,
    coupling: Coupling = "direct",
    iteration_tol: float = ITERATION_TOL,
    max_iterations: int = MAX_ITERATIONS,
) -> Marcher:
    """Operators for marching ``vehicles`` over ``bridge`` in blocks (:func:`initial_state`, :func:`march`).

    Parameters as in :func:`solve`; ``dt_s`` is the integration step, s, and ``abutment_transition_m`` the
    rail transition beyond an abutment on a spring (:attr:`SolverInput.abutment_transition_m`).
    """
    if coupling not in COUPLINGS:
        raise ValueError(f"coupling={coupling!r} must be 'direct' or 'iterative'")
    if not 0.0 < iteration_tol < 1.0:
        raise ValueError(f"iteration_tol={iteration_tol} must lie in (0, 1)")
    if max_iterations < 1:
        raise ValueError(f"max_iterations={max_iterations} must be >= 1")
    integ = integrator or newmark()
    c0, c1 = integ.c0(dt_s), integ.c1(dt_s)
    Kv_hat = c0 * vehicles.M + (1 + integ.alpha) * (c1 * vehicles.C + vehicles.K)
    Hv = np.ascontiguousarray(np.linalg.inv(Kv_hat)) if vehicles.n_dof else np.zeros((0, 0))
    vops = VehicleOperators(M=np.ascontiguousarray(vehicles.M), C=np.ascontiguousarray(vehicles.C),
                            K=np.ascontiguousarray(vehicles.K), H=Hv, g=np.ascontiguousarray(vehicles.gravity_n),
                            contact_dofs=np.ascontiguousarray(vehicles.contact_dofs),
                            force_loads_n=np.ascontiguousarray(vehicles.force_loads_n))
    pidx = np.zeros((len(points), 4), dtype=np.int64)
    pval = np.zeros((len(points), 4))
    pkind = np.zeros(len(points), dtype=np.int64)
    for i, (x, q) in enumerate(points):
        kind, deriv = _KIND[q]
        ii, vv = bridge.model.rows(np.array([x]), deriv)
        pidx[i], pval[i], pkind[i] = ii[0], vv[0], kind
    bops: BridgeOperators
    rows: Points
    if formulation == "fe":
        bops = _fe_operators(bridge, float(dt_s), integ)
        rows = FEPoints(idx=pidx, val=pval, kind=pkind)
    elif formulation == "modal":
        k = n_modes or bridge.config.modes or bridge.modes.omega_rad_s.size
        Phi, om = _modal_basis(bridge, k)
        om2 = om**2
        bops = ModalOperators(Phi=Phi, om2=np.ascontiguousarray(om2),
                              cm=np.ascontiguousarray(bridge.rayleigh_a + bridge.rayleigh_b * om2))
        srow = np.zeros((len(points), k))
        for i in range(len(points)):
            srow[i] = pval[i] @ Phi[pidx[i]]
        rows = ModalPoints(row=srow, kind=pkind)
    else:
        raise ValueError(f"formulation={formulation!r} must be 'fe' or 'modal'")
    scheme = _scheme(integ, dt_s, energy=energy)
    if isinstance(bops, ModalOperators):
        check_bridge(bops, scheme)  # FEOperators: checked once in the cached _fe_operators
    check_fixed(bops, vops, rows, scheme)
    it_ops = iterative_operators(vops, scheme) if coupling == "iterative" else None
    return Marcher(bridge=bridge, vehicles=vehicles, formulation=formulation, integrator=integ, dt_s=float(dt_s),
                   energy=energy, abutment_transition_m=abutment_transition_m, vehicle_ops=vops, bridge_ops=bops,
                   point_rows=rows, scheme=scheme, coupling=coupling, iterative_ops=it_ops,
                   iteration_tol=float(iteration_tol), max_iterations=int(max_iterations))


def _step_rows(mr: Marcher, inp: SolverInput) -> StepRows:
    """The kernels' per-step inputs for the steps of ``inp``, one row per step (the only place they are made)."""
    if inp.speed_mps is None:
        raise ValueError("marching in blocks needs SolverInput.speed_mps (solve() differentiates x_lead_m)")
    vs = mr.vehicles
    x_lead = np.ascontiguousarray(inp.x_lead_m, dtype=float)
    nt = x_lead.size
    shape = (nt, vs.axle_offsets_m.size)
    z = np.zeros(shape) if inp.track_z_m is None else np.asarray(inp.track_z_m, dtype=float)
    zs = np.zeros(shape) if inp.track_slope is None else np.asarray(inp.track_slope, dtype=float)
    zc = np.zeros(shape) if inp.track_curvature_1_m is None else np.asarray(inp.track_curvature_1_m, float)
    cx = x_lead[:, None] - vs.contact_offsets_m[None, :]
    fx = x_lead[:, None] - vs.force_offsets_m[None, :]
    cidx, (cval, cval1, cval2) = _rows(mr.bridge, cx, (0, 1, 2), mr.abutment_transition_m)
    xd = np.broadcast_to(np.asarray(inp.speed_mps, dtype=float), (nt,)).copy()
    xdd = np.broadcast_to(np.asarray(inp.acceleration_mps2, dtype=float), (nt,)).copy()
    ca = vs.contact_axles
    hd = np.ascontiguousarray(xd[:, None] * zs[:, ca])
    hdd = np.ascontiguousarray(xd[:, None] ** 2 * zc[:, ca] + xdd[:, None] * zs[:, ca])
    fidx, (fval,) = _rows(mr.bridge, fx, (0,), mr.abutment_transition_m)
    h = np.ascontiguousarray(z[:, ca]) if ca.size else np.zeros((nt, 0))
    return StepRows(cidx=cidx, cval=cval, cval1=cval1, cval2=cval2, h=h, hd=hd, hdd=hdd, xd=xd, xdd=xdd, fidx=fidx,
                    fval=fval)


def _first(inp: SolverInput) -> SolverInput:
    """The first step of ``inp``."""
    def head(a: _Field) -> _Field:
        return a[:1] if isinstance(a, np.ndarray) and a.ndim else a

    return SolverInput(x_lead_m=np.asarray(inp.x_lead_m, dtype=float)[:1], dt_s=inp.dt_s,
                       track_z_m=head(inp.track_z_m), track_slope=head(inp.track_slope),
                       track_curvature_1_m=head(inp.track_curvature_1_m),
                       speed_mps=head(inp.speed_mps), acceleration_mps2=head(inp.acceleration_mps2),
                       abutment_transition_m=inp.abutment_transition_m)


def initial_state(mr: Marcher, inp: SolverInput, *, initial_u: NDArray[np.float64] | None = None) -> MarchState:
    """The state at the first step of ``inp``: static equilibrium of the vehicles on the deflected bridge and the
    track, or ``initial_u`` released from rest (bridge-only runs, see :func:`solve`)."""
    return _initial(mr, _step_rows(mr, _first(inp)), initial_u)


def _initial(mr: Marcher, rows: StepRows, initial_u: NDArray[np.float64] | None) -> MarchState:
    """:func:`initial_state` from the kernel rows of the first step (row 0 of ``rows``)."""
    vs = mr.vehicles
    cidx, cval = rows.cidx, rows.cval
    n = mr.bridge.model.n_dof
    nc = vs.contact_dofs.size
    if initial_u is not None and nc:
        raise ValueError("initial_u is for bridge-only runs (no contacts)")
    cN = _sparse_rows(cidx[0], cval[0], n)
    fN = _sparse_rows(rows.fidx[0], rows.fval[0], n)
    if mr.formulation == "fe":
        if initial_u is not None:
            u0, q0, lam0 = np.array(initial_u, dtype=float), np.zeros(vs.n_dof), np.zeros(0)
            a0 = spla.spsolve(mr.bridge.model.M.tocsc(), -(mr.bridge.model.K @ u0))
        else:
            u0, q0, lam0 = _static_fe(mr.bridge, vs, cN, fN, rows.h[0])
            a0 = np.zeros(n)
        b0 = (u0, np.zeros(n), np.asarray(a0, dtype=float))
        u_phys = u0
    else:
        assert isinstance(mr.bridge_ops, ModalOperators)
        Phi, om2 = mr.bridge_ops.Phi, mr.bridge_ops.om2
        k = om2.size
        if initial_u is not None:
            eta0 = Phi.T @ (mr.bridge.model.M @ np.asarray(initial_u, dtype=float))
            q0, lam0 = np.zeros(vs.n_dof), np.zeros(0)
            a0 = -om2 * eta0
        else:
            eta0, q0, lam0 = _static_modal(om2, vs, cN @ Phi, fN @ Phi, rows.h[0])
            a0 = np.zeros(k)
        b0 = (eta0, np.zeros(k), a0)
        u_phys = Phi @ eta0
    qd0, qdd0 = _contact_rates(vs, u_phys, cidx, rows.cval1, rows.cval2, rows.xd, rows.xdd, rows.hd, rows.hdd)
    return MarchState(steps_out=0, bridge=b0, q=q0, qd=qd0, qdd=qdd0, lam=lam0)


def march(mr: Marcher, inp: SolverInput, state: MarchState | None) -> tuple[Response, MarchState]:
    """March the steps of ``inp`` on from ``state``: ``response, state = march(marcher, inp, state)``.

    The first call (``state`` from :func:`initial_state`, or ``None`` for the static start at the first step of
    ``inp``, the same state) outputs the start state as its first sample and steps the remaining rows of ``inp``;
    every later call steps all rows of ``inp``, which continue the previous ones on the same grid. The
    concatenated responses equal one :func:`solve` over all the steps, bit for bit. ``state`` is not modified;
    ``inp.speed_mps`` must be given.

    Raises
    ------
    CouplingNotConverged
        The iterative coupling: a step did not converge within ``max_iterations`` (its time and residual named).

    Returns
    -------
    Response
        The block's outputs, ``t_s`` counted from the start of the pass.
    MarchState
        The state after the block's last step.
    """
    if float(inp.dt_s) != mr.dt_s:
        raise ValueError(f"inp.dt_s={inp.dt_s} differs from the prepared dt_s={mr.dt_s}")
    vs = mr.vehicles
    rows = _step_rows(mr, inp)
    nb = rows.xd.shape[0]
    if state is None:
        state = _initial(mr, rows, None)
    if state.last_rows is None:
        t_first, krows = 0, rows
    else:
        t_first = 1
        # field by field of two StepRows: the previous block's last row before this block's rows
        krows = StepRows._make(np.ascontiguousarray(np.concatenate([a, b]))
                               for a, b in zip(state.last_rows, rows, strict=True))
    b0, b1, b2 = (x.copy() for x in state.bridge)
    ks = KernelState(u=b0, v=b1, a=b2, q=state.q.copy(), qd=state.qd.copy(), qdd=state.qdd.copy(),
                     lam=state.lam.copy())
    check_block(mr.bridge_ops, mr.vehicle_ops, krows, ks)
    ops, pts = mr.bridge_ops, mr.point_rows
    if mr.coupling == "iterative":
        bout, qh, qddh, lamh, en, its = _march_iterative(mr, krows, ks, t_first, state.steps_out)
    else:
        if isinstance(ops, FEOperators) and isinstance(pts, FEPoints):
            out = march_fe(ops, mr.vehicle_ops, krows, pts, ks, mr.scheme)
        elif isinstance(ops, ModalOperators) and isinstance(pts, ModalPoints):
            out = march_modal(ops, mr.vehicle_ops, krows, pts, ks, mr.scheme)
        else:  # prepare() pairs them (check_fixed refuses a mix)
            raise TypeError(f"{type(ops).__name__} with {type(pts).__name__}")
        # the kernel outputs every row, the prepended one too (a copy of the previous block's last output; the
        # kernel steps nothing at its row 0): dropped, so the compiled kernel is the one-shot's and the blocks
        # match it bit for bit
        bout, qh, qddh, lamh, en = (a[t_first:] for a in out)
        its = np.zeros(nb, dtype=np.int64)
    no = nb
    na = vs.axle_offsets_m.size
    cf = np.zeros((no, na))
    if vs.contact_dofs.size:
        cf[:, vs.contact_axles] = lamh
    if vs.force_axles.size:
        cf[:, vs.force_axles] = vs.force_loads_n[None, :]
    t = ((state.steps_out + np.arange(no)) * mr.dt_s).astype(np.float64)
    x_lead = np.asarray(inp.x_lead_m, dtype=float)
    axle_x = x_lead[:, None] - vs.axle_offsets_m[None, :]
    resp = Response(t_s=t, bridge=bout, q=qh, qdd=qddh, contact_force_n=cf, axle_x_m=axle_x, energy_j=en,
                    iterations=its)
    last = StepRows._make(np.ascontiguousarray(a[-1:]) for a in rows) if nb else state.last_rows
    return resp, MarchState(steps_out=state.steps_out + no, bridge=(ks.u, ks.v, ks.a), q=ks.q, qd=ks.qd, qdd=ks.qdd,
                            lam=ks.lam, last_rows=last)


def _march_iterative(mr: Marcher, krows: StepRows, ks: KernelState, t_first: int, steps_out: int
                     ) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray, NDArray[np.int64]]:
    """The iterative kernels over ``krows`` (row 0 not stepped, dropped when ``t_first``); raises
    :class:`CouplingNotConverged` at the first step that did not converge."""
    ops, pts, it = mr.bridge_ops, mr.point_rows, mr.iterative_ops
    assert it is not None  # prepare() makes them for coupling = "iterative"
    out: IterativeOutput
    tol, n_it = mr.iteration_tol, mr.max_iterations
    if isinstance(ops, FEOperators) and isinstance(pts, FEPoints):
        out = march_fe_iterative(ops, mr.vehicle_ops, it, krows, pts, ks, mr.scheme, tol=tol, max_iterations=n_it)
    elif isinstance(ops, ModalOperators) and isinstance(pts, ModalPoints):
        out = march_modal_iterative(ops, mr.vehicle_ops, it, krows, pts, ks, mr.scheme, tol=tol,
                                    max_iterations=n_it)
    else:  # prepare() pairs them (check_fixed refuses a mix)
        raise TypeError(f"{type(ops).__name__} with {type(pts).__name__}")
    if out.failed_step >= 0:
        # kernel row r of this block is step steps_out − t_first + r of the pass
        step = steps_out - t_first + out.failed_step
        raise CouplingNotConverged(step=step, t_s=step * mr.dt_s, residual=out.residual,
                                   iterations=mr.max_iterations, tol=mr.iteration_tol)
    return (out.bridge[t_first:], out.q[t_first:], out.qdd[t_first:], out.lam[t_first:], out.energy[t_first:],
            out.iterations[t_first:])


def solve(
    bridge: Bridge,
    vehicles: VehicleSet,
    inp: SolverInput,
    *,
    points: tuple[BridgePoint, ...] = (),
    formulation: Formulation = "fe",
    n_modes: int | None = None,
    integrator: Integrator | None = None,
    energy: bool = False,
    initial_u: NDArray[np.float64] | None = None,
    coupling: Coupling = "direct",
    iteration_tol: float = ITERATION_TOL,
    max_iterations: int = MAX_ITERATIONS,
) -> Response:
    """March the coupled problem over the steps of ``inp`` (one :func:`march` of all of them).

    Parameters
    ----------
    bridge, vehicles
        The structure and the train.
    inp
        Axle motion and track elevation on the integration grid.
    points
        Bridge outputs ``(x_m, quantity)``: displacement (m), velocity (m/s), acceleration (m/s²) or
        rotation (rad, ``dw/dx``).
    formulation
        ``"fe"`` (full finite elements) or ``"modal"`` (first ``n_modes`` modes).
    n_modes
        Modes kept by ``"modal"``; default ``bridge.config.modes`` or all computed modes.
    integrator
        Newmark average acceleration by default.
    energy
        Also return the mechanical energy at every step (slower).
    initial_u
        Bridge-only runs: initial FE displacement (released from rest); default static equilibrium.
    coupling
        ``"direct"`` (Lagrange multipliers, exact every step) or ``"iterative"`` (bridge and vehicles solved
        apart and iterated on the contact forces, see the module docstring).
    iteration_tol, max_iterations
        The iterative coupling: relative change of the contact forces (∞-norm) that ends a step, and the most
        iterations of a step before :class:`CouplingNotConverged` is raised.

    Notes
    -----
    A long run need not hold every step: :func:`prepare`, :func:`initial_state` and :func:`march` advance the
    same equations block by block with the state carried between blocks.
    """
    mr = prepare(bridge, vehicles, dt_s=inp.dt_s, points=points, formulation=formulation, n_modes=n_modes,
                 integrator=integrator, energy=energy, abutment_transition_m=inp.abutment_transition_m,
                 coupling=coupling, iteration_tol=iteration_tol, max_iterations=max_iterations)
    if inp.speed_mps is None:
        x_lead = np.asarray(inp.x_lead_m, dtype=float)
        inp = replace(inp, speed_mps=np.gradient(x_lead, inp.dt_s) if x_lead.size > 1 else np.zeros(x_lead.size))
    resp, _ = march(mr, inp, None if initial_u is None else initial_state(mr, inp, initial_u=initial_u))
    return resp
