"""Marching a pass in blocks (:func:`simulator.interaction.solve.march`, state carried between blocks) gives the
one-shot :func:`~simulator.interaction.solve.solve`.

Oracle: the one-shot solve of the same steps; equality is bit for bit (the same compiled kernel does the same
arithmetic, the block boundary only hands the state and the last step's rows over), for the finite-element and
the modal formulations, Newmark and HHT-α, with a block size that divides neither the steps nor the axle spacing.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from simulator.integrators import Integrator, hht, newmark
from simulator.interaction.solve import Response, SolverInput, initial_state, march, prepare, solve
from simulator.irregularity import make_profile
from simulator.run import prepare_pass
from simulator.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
CASES = {
    # one wheel on a 25 m span, rigid smooth track, 1901 steps
    "sprung_mass": ("sprung_mass_25m.toml", False),
    # two coupled two-axle vehicles (4 wheels), ISO class A track, springs at the abutments
    "two_axle_iso": ("two_axle_pair_iso_a.toml", True),
    # two 10-DOF coaches (8 wheels) over three spans in series
    "viaduct": ("viaduct_two_car_10dof.toml", False),
}


def _case(name: str, n_steps: int | None = None) -> tuple:  # type: ignore[type-arg]
    file, track = CASES[name]
    s = load_scenario(ROOT / "configs" / "scenarios" / file)
    setup = prepare_pass(s)
    nt = n_steps or int(round(setup.t_end_s / setup.dt_s)) + 1
    t = np.arange(nt) * setup.dt_s
    x = np.asarray(setup.x0_m + setup.op.speed_mps * t, dtype=np.float64)
    ax = x[:, None] - setup.vehicles.axle_offsets_m[None, :]
    z = zs = zc = None
    if track:
        prof = make_profile(s.track, x_start_m=float(ax.min()) - 1.0, x_end_m=float(ax.max()) + 1.0)
        z, zs, zc = prof.elevation_m(ax), prof.slope(ax), prof.curvature(ax)
    inp = SolverInput(x_lead_m=x, dt_s=setup.dt_s, track_z_m=z, track_slope=zs, track_curvature_1_m=zc,
                      speed_mps=np.full(nt, setup.op.speed_mps), abutment_transition_m=s.track.abutment_transition_m)
    pts = tuple((float(q.x_m), q.quantity) for q in s.sensors if q.on == "bridge" and q.x_m is not None)
    return setup, inp, pts


def _rows(inp: SolverInput, a: int, b: int) -> SolverInput:
    def cut(v):  # type: ignore[no-untyped-def]
        return v[a:b] if isinstance(v, np.ndarray) and v.ndim else v

    return dataclasses.replace(inp, **{f.name: cut(getattr(inp, f.name)) for f in dataclasses.fields(inp)})


def _blocks(setup, inp: SolverInput, pts, block: int, **kw) -> Response:  # type: ignore[no-untyped-def]
    mr = prepare(setup.bridge, setup.vehicles, dt_s=inp.dt_s, points=pts,
                 abutment_transition_m=inp.abutment_transition_m, **kw)
    state = initial_state(mr, inp)
    parts = []
    nt = inp.x_lead_m.size
    for a in range(0, nt, block):
        r, state = march(mr, _rows(inp, a, a + block), state)
        parts.append(r)
    assert state.steps_out == nt
    return Response(**{f.name: np.concatenate([getattr(p, f.name) for p in parts])
                       for f in dataclasses.fields(Response)})


@pytest.mark.parametrize("integrator", [newmark(), hht(-0.1)], ids=["newmark", "hht"])
@pytest.mark.parametrize("formulation", ["fe", "modal"])
@pytest.mark.parametrize("name", list(CASES))
def test_blocks_equal_one_shot(name: str, formulation: str, integrator: Integrator) -> None:
    setup, inp, pts = _case(name, n_steps=1900 if name == "viaduct" else None)
    kw = {"formulation": formulation, "integrator": integrator, "energy": formulation == "modal"}
    if formulation == "modal":
        kw["n_modes"] = 8
    one = solve(setup.bridge, setup.vehicles, inp, points=pts, **kw)  # type: ignore[arg-type]
    for block in (373, 1):  # neither divides the steps; 1: every step is a block
        if block == 1 and name != "sprung_mass":
            continue
        got = _blocks(setup, inp, pts, block, **kw)
        for f in dataclasses.fields(Response):
            np.testing.assert_array_equal(getattr(got, f.name), getattr(one, f.name), err_msg=f.name)


def test_march_does_not_modify_the_state() -> None:
    setup, inp, pts = _case("sprung_mass", n_steps=200)
    mr = prepare(setup.bridge, setup.vehicles, dt_s=inp.dt_s, points=pts)
    s0 = initial_state(mr, inp)
    copies = [a.copy() for a in (*s0.bridge, s0.q, s0.qd, s0.qdd, s0.lam)]
    r1, _ = march(mr, inp, s0)
    r2, _ = march(mr, inp, s0)
    np.testing.assert_array_equal(r1.bridge, r2.bridge)
    for a, b in zip(copies, (*s0.bridge, s0.q, s0.qd, s0.qdd, s0.lam), strict=True):
        np.testing.assert_array_equal(a, b)


def test_march_needs_the_speed() -> None:
    setup, inp, pts = _case("sprung_mass", n_steps=20)
    mr = prepare(setup.bridge, setup.vehicles, dt_s=inp.dt_s, points=pts)
    with pytest.raises(ValueError, match="speed_mps"):
        initial_state(mr, dataclasses.replace(inp, speed_mps=None))
