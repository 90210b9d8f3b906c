"""Monolithic solver against independent truth: energy balance, rigid-ground closed form,
Fryba's moving-load series, convergence in n, impulse momentum, dense assembly."""

import numpy as np
import pytest
from scipy.linalg import expm

from vbfmu.channels import make_channels
from vbfmu.config.loader import validate_experiment
from vbfmu.monolithic import integrate, solve_monolithic
from vbfmu.physics.coupled import ModalSystem
from vbfmu.scenario import build_scenario

CAR = dict(type="rigid_2dof", m=2000.0, I=1500.0, a=3.0, k1=4.0e5, k2=4.5e5, c1=0.0, c2=0.0,
           speed=10.0, initial={"y1": 0.01, "y2": -0.02, "y1_dot": 0.1})


def scenario(vehicle=None, bridge=None, options=None, time=None, events=None, road=None,
             mono=None):
    vehicle = vehicle or {}
    base = CAR if vehicle.get("type", "rigid_2dof") == "rigid_2dof" else {}
    data = {"vehicle": dict(base, **vehicle)}
    if bridge is not False:
        data["bridge"] = dict(dict(L=30.0, rho=1000.0, EI=1.0e9, n_modes=6,
                                   support="simply-supported", basis="sine"), **(bridge or {}))
    for key, val in (("options", options), ("time", time), ("events", events),
                     ("road", road), ("monolithic", mono)):
        if val is not None:
            data[key] = val
    return build_scenario(validate_experiment(data, "test.yaml"))


# ---------------------------------------------------------------------------------------
# energy
# ---------------------------------------------------------------------------------------


def _energy_terms(sc, tr, mask_t=None):
    """Total energy E and the powers into the system, computed here from the physics
    objects (not from the solver's right-hand side). ``mask_t``: decide which contacts are
    on the span at that time instead of at each sample (for one stretch between events)."""
    br, veh = sc.bridge, sc.vehicle
    model = sc.model
    t, q, qd, u, ud = tr.t, tr.q, tr.qd, tr.u, tr.ud
    E = 0.5 * np.einsum("ti,ij,tj->t", qd, br.M, qd) + 0.5 * np.einsum("ti,ij,tj->t", q, br.K, q)
    E += 0.5 * np.einsum("ti,ij,tj->t", ud, veh.M, ud) + 0.5 * np.einsum("ti,ij,tj->t", u, veh.K, u)
    P_in = np.zeros_like(t)  # power of the loads and of the traction keeping v constant
    P_diss = np.einsum("ti,ij,tj->t", qd, br.C, qd)
    for j, c in enumerate(veh.contacts):
        x = sc.x_ref0 + c.offset + sc.speed * t
        xm = x if mask_t is None else sc.x_ref0 + c.offset + sc.speed * mask_t
        on = ((xm >= 0) & (xm <= br.params.L)) * np.ones_like(x)
        phi = br.basis.phi(x) * on[:, None]
        dphi = br.basis.dphi(x) * on[:, None]
        w = np.einsum("ti,ti->t", phi, q)
        wt = np.einsum("ti,ti->t", phi, qd)  # material velocity of the deck
        wx = np.einsum("ti,ti->t", dphi, q)  # slope
        rel = u[:, c.dof] - w
        reld = ud[:, c.dof] - wt - (sc.speed * wx if sc.convective else 0.0)
        E += 0.5 * c.k * rel**2
        Fs = -c.k * rel  # spring force on the ground (compression +)
        Fd = -c.c * reld
        P_in += -model.P[j] * wt + Fs * sc.speed * wx
        if sc.convective:
            P_in += Fd * sc.speed * wx
        P_diss += c.c * reld**2
    return E, P_in, P_diss


def _cumulative(t, p):
    """Cumulative Simpson-like integral (trapezoid with end correction is not enough):
    integrate a cubic spline of the samples."""
    from scipy.interpolate import CubicSpline

    return CubicSpline(t, p).antiderivative()(t)


@pytest.mark.parametrize("basis", [("simply-supported", "sine"), ("clamped-clamped", "eigen"),
                                   ("clamped-clamped", "cosine")])
def test_energy_balance_undamped_with_gravity(basis):
    """No damping: E(t) - E(0) equals the work of the moving weights and of the traction
    that keeps the speed constant, to the solver tolerance."""
    sc = scenario(bridge=dict(support=basis[0], basis=basis[1], n_modes=4),
                  options={"gravity": True}, time={"t_end": 1.0, "output_dt": 2e-4})
    tr = integrate(sc, rtol=1e-10, atol=1e-14)
    assert tr.status == "success"
    E, P_in, P_diss = _energy_terms(sc, tr)
    assert np.all(P_diss == 0)
    W = _cumulative(tr.t, P_in)
    scale = np.max(np.abs(E - E[0])) + np.max(np.abs(W))
    assert scale > 0
    np.testing.assert_allclose(E - E[0], W, rtol=0, atol=2e-7 * scale)


def test_entering_and_leaving_the_span():
    """The car starts on the approach and leaves the bridge: restarts at the four contact
    events, rigid ground (w = 0) off the span, and the energy balance holds throughout."""
    sc = scenario(vehicle=dict(x0=-5.0), options={"gravity": True},
                  time={"t_end": 4.0, "output_dt": 5e-4})
    np.testing.assert_allclose(sc.events, [0.2, 0.5, 3.2, 3.5])
    tr = integrate(sc, rtol=1e-10, atol=1e-14)
    assert tr.status == "success" and tr.counters["segments"] == 5
    E, _, _ = _energy_terms(sc, tr)
    # the traction power jumps where a contact meets the support slope: integrate it
    # stretch by stretch, each with the contacts on the span in that stretch
    W = np.zeros_like(tr.t)
    bounds = [0.0, *sc.events, sc.t_end]
    kind = sc.out_event
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        # the stretch's samples: from the one just after the event at a to the one just
        # before the event at b
        at_a, at_b = np.abs(tr.t - a) <= 1e-12, np.abs(tr.t - b) <= 1e-12
        sel = ((tr.t > a) & (tr.t < b)) | (at_a & (kind != -1)) | (at_b & (kind == -1)) \
            | (at_b & (b == sc.t_end))
        _, P, _ = _energy_terms(sc, type(tr)(tr.t[sel], tr.q[sel], tr.qd[sel], tr.u[sel],
                                             tr.ud[sel], "", ""), mask_t=0.5 * (a + b))
        Wk = _cumulative(tr.t[sel], P)
        i0 = int(np.flatnonzero(sel)[0])
        W[sel] = W[i0 - 1 if i0 else 0] + Wk  # continued from the sample just before a
    scale = np.max(np.abs(E - E[0])) + np.max(np.abs(W))
    np.testing.assert_allclose(E - E[0], W, rtol=0, atol=2e-7 * scale)
    r = make_channels(sc, tr.t, tr.q, tr.qd, tr.u, tr.ud)
    for c in ("rear", "front"):
        x = r[f"contact.{c}.x"]
        off = (x < 0) | (x > 30.0)
        np.testing.assert_array_equal(r[f"contact.{c}.w"][off], 0.0)
    assert np.abs(r["bridge.w_mid"][tr.t < 0.2]).max() == 0.0  # untouched before entry
    assert np.abs(r["bridge.w_mid"][tr.t > 3.5]).max() > 0  # free vibration after exit


def test_energy_balance_damped():
    """Tire dampers and bridge damping: energy loss equals the dissipated work (plus the
    traction work), also with the convective term."""
    sc = scenario(vehicle=dict(c1=3000.0, c2=2500.0), bridge=dict(damping_ratio=0.02),
                  options={"convective_terms": True}, time={"t_end": 1.5, "output_dt": 2e-4})
    tr = integrate(sc, rtol=1e-10, atol=1e-14)
    E, P_in, P_diss = _energy_terms(sc, tr)
    W_in, W_d = _cumulative(tr.t, P_in), _cumulative(tr.t, P_diss)
    assert W_d[-1] > 0.5 * E[0]  # a real test: most of the energy is dissipated
    np.testing.assert_allclose(E - E[0], W_in - W_d, rtol=0, atol=2e-7 * E[0])


def test_free_vibration_after_the_load_leaves():
    """A moving force crosses and leaves: afterwards the undamped bridge keeps its energy."""
    sc = scenario(vehicle=dict(type="moving_force", forces=[1e5], offsets=[0.0], speed=20.0),
                  time={"t_end": 3.0, "output_dt": 0.01})
    assert sc.events == [pytest.approx(1.5)]
    tr = integrate(sc, rtol=1e-11, atol=1e-14)
    br = sc.bridge
    E = 0.5 * np.einsum("ti,ij,tj->t", tr.qd, br.M, tr.qd) + \
        0.5 * np.einsum("ti,ij,tj->t", tr.q, br.K, tr.q)
    after = tr.t >= 1.5
    assert E[after][0] > 0
    np.testing.assert_allclose(E[after], E[after][0], rtol=1e-9)


# ---------------------------------------------------------------------------------------
# limits and closed forms
# ---------------------------------------------------------------------------------------


def _rigid_ground_closed_form(sc, t):
    M, C, K = sc.vehicle.rigid_ground_matrices()
    nv = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((nv, nv)), np.eye(nv)], [-Minv @ K, -Minv @ C]])
    z0 = np.concatenate([sc.u0, sc.ud0])
    return np.array([expm(A * (ti - t[0])) @ z0 for ti in t])


def test_rigid_ground_is_the_closed_form():
    sc = scenario(vehicle=dict(c1=1500.0, c2=1800.0), bridge=False,
                  time={"t_end": 2.0, "output_dt": 0.01})
    r = solve_monolithic(sc, rtol=1e-11, atol=1e-14)
    Z = _rigid_ground_closed_form(sc, r.time)
    for i, d in enumerate(("y1", "y2")):
        peak = np.abs(Z[:, i]).max()
        np.testing.assert_allclose(r[f"vehicle.{d}"], Z[:, i], rtol=0, atol=1e-9 * peak)
        np.testing.assert_allclose(r[f"vehicle.{d}_dot"], Z[:, 2 + i], rtol=0,
                                   atol=1e-9 * np.abs(Z[:, 2 + i]).max())
    assert "bridge.w_mid" not in r.channels
    np.testing.assert_array_equal(r["contact.front.w"], 0.0)


def test_very_stiff_bridge_gives_rigid_ground_response():
    """A bridge much stiffer than the tires barely moves: the car's response tends to the
    2-DOF free vibration on rigid ground, the deviation falling like 1/EI."""
    errs = []
    for EI in (1.0e10, 1.0e11):
        sc = scenario(vehicle=dict(c1=1500.0, c2=1800.0),
                      bridge=dict(L=20.0, EI=EI, n_modes=3, support="clamped-clamped",
                                  basis="eigen"),
                      time={"t_end": 0.3, "output_dt": 0.005})
        r = solve_monolithic(sc, rtol=1e-9, atol=1e-12)
        assert r.status == "success"
        Z = _rigid_ground_closed_form(sc, r.time)
        errs.append(max(np.abs(r[f"vehicle.{d}"] - Z[:, i]).max() / np.abs(Z[:, i]).max()
                        for i, d in enumerate(("y1", "y2"))))
    assert errs[1] < 2e-3
    assert errs[0] / errs[1] == pytest.approx(10.0, rel=0.3)


def _fryba_midspan(t, P, L, rho, EI, v, K):
    """Fryba's series for a constant force P moving over a simply supported beam at rest:
    w(L/2, t) = -sum_k 2 P / (rho L (w_k^2 - W_k^2)) (sin W_k t - W_k / w_k sin w_k t)
    sin(k pi / 2), W_k = k pi v / L, 0 <= t <= L / v (w upward)."""
    k = np.arange(1, K + 1)[:, None]
    wk = (k * np.pi / L) ** 2 * np.sqrt(EI / rho)
    Wk = k * np.pi * v / L
    terms = 2 * P / (rho * L * (wk**2 - Wk**2)) * (np.sin(Wk * t) - Wk / wk * np.sin(wk * t))
    return -(terms * np.sin(k * np.pi / 2)).sum(axis=0)


@pytest.mark.parametrize("alpha", [0.1, 0.5])
def test_moving_force_matches_fryba(alpha):
    L, rho, EI, P = 25.0, 5000.0, 5.0e9, 1.0e5
    w1 = (np.pi / L) ** 2 * np.sqrt(EI / rho)
    v = alpha * L * w1 / np.pi  # speed parameter alpha = pi v / (L w1)
    n = 10
    sc = scenario(vehicle=dict(type="moving_force", forces=[P], offsets=[0.0], speed=v),
                  bridge=dict(L=L, rho=rho, EI=EI, n_modes=n),
                  time={"output_dt": L / v / 400})
    r = solve_monolithic(sc, rtol=1e-10, atol=1e-12)
    t = r.time
    w_st = P * L**3 / (48 * EI)
    # the same n terms: equal to the solver tolerance
    np.testing.assert_allclose(r["bridge.w_mid"], _fryba_midspan(t, P, L, rho, EI, v, n),
                               rtol=0, atol=1e-8 * w_st)
    # the converged series (500 terms): mid-span truncation error of 10 terms is small
    exact = _fryba_midspan(t, P, L, rho, EI, v, 500)
    np.testing.assert_allclose(r["bridge.w_mid"], exact, rtol=0, atol=3e-4 * w_st)
    # dynamic amplification against the series on a much finer time grid
    tf = np.linspace(0.0, L / v, 8001)
    daf_exact = np.abs(_fryba_midspan(tf, P, L, rho, EI, v, 500)).max() / w_st
    daf = np.abs(r["bridge.w_mid"]).max() / w_st
    assert daf == pytest.approx(daf_exact, rel=2e-3)
    assert daf > 1.0
    # the contact force of a moving force is the force itself
    np.testing.assert_allclose(r["contact.p1.F"], P)


def test_convergence_in_n_complete_basis():
    """Deflection under the front wheel with the complete clamped basis converges as n
    grows (differences shrink at every doubling)."""
    vals = []
    for n in (3, 6, 12, 24):
        sc = scenario(bridge=dict(support="clamped-clamped", basis="eigen", n_modes=n,
                                  EI=2.0e8),
                      vehicle=dict(c1=3000.0, c2=3000.0, initial={}),
                      options={"gravity": True}, time={"t_end": 0.6, "output_dt": 0.05})
        r = solve_monolithic(sc, rtol=1e-8, atol=1e-12)
        assert r.status == "success"
        vals.append(r["contact.front.w"])
    d = [np.abs(vals[i + 1] - vals[i]).max() for i in range(3)]
    peak = np.abs(vals[-1]).max()
    assert d[0] > d[1] > d[2]
    assert d[2] < 2e-3 * peak


# ---------------------------------------------------------------------------------------
# impulse
# ---------------------------------------------------------------------------------------


def test_impulse_velocity_jump_is_rigid_body_momentum():
    I0, t_imp = 1200.0, 0.5
    base = dict(vehicle=dict(c1=3600.0, c2=3600.0), time={"t_end": 1.0, "output_dt": 0.01})
    sc1 = scenario(events={"impulse": {"I0": I0, "contact": "front", "t": t_imp}}, **base)
    sc0 = scenario(**base)
    assert sc1.events == [t_imp]
    r1, r0 = solve_monolithic(sc1), solve_monolithic(sc0)
    # the result holds the samples just before (-1) and just after the impulse at t_imp
    i = int(np.flatnonzero(r1.event == -1)[0])
    assert r1.time[i] == r1.time[i + 1] == pytest.approx(t_imp, abs=1e-12)
    m, I, a = CAR["m"], CAR["I"], CAR["a"]
    dyc, dth = I0 / m, I0 * (a / 2) / I  # heave momentum and moment about the centre
    expect = {"y1_dot": dyc - a / 2 * dth, "y2_dot": dyc + a / 2 * dth}
    g = r1.on_grid()
    for ch, dv in expect.items():
        v = r1[f"vehicle.{ch}"]
        assert v[i + 1] - v[i] == pytest.approx(dv, rel=1e-9)
        before = g.time < t_imp  # nothing of the impulse before it
        np.testing.assert_allclose(g[f"vehicle.{ch}"][before], r0[f"vehicle.{ch}"][before],
                                   rtol=0, atol=1e-12)
    for ch in ("vehicle.y1", "vehicle.y2", "bridge.w_mid"):  # displacements continuous
        assert abs(r1[ch][i + 1] - r1[ch][i]) < 1e-12


# ---------------------------------------------------------------------------------------
# second method: the fast modal right-hand side equals the dense K_a, C_a form
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("opts", [
    dict(),
    dict(options={"gravity": True, "convective_terms": True}),
    dict(road={"profile": "sine", "y0": 0.01, "Lr": 3.0}, options={"convective_terms": True}),
    dict(bridge=dict(support="clamped-clamped", basis="cosine", n_modes=5),
         options={"gravity": True}),
    dict(bridge=dict(support="clamped-clamped", basis="eigen", n_modes=7),
         vehicle=dict(c1=1000.0, c2=2000.0)),
])
@pytest.mark.parametrize("t", [0.2, 2.95])  # both contacts on / the front one off the span
def test_modal_rhs_matches_dense_assembly(opts, t):
    opts = dict(opts)
    opts.setdefault("bridge", {})
    opts["bridge"] = dict(opts["bridge"], damping_ratio=0.03)
    opts["vehicle"] = dict(opts.get("vehicle", {}), c1=1000.0)
    sc = scenario(time={"t_end": 3.5}, **opts)
    model = sc.model
    ms = ModalSystem(model)
    rng = np.random.default_rng(7)
    n, nv = model.n, model.nv
    q, qd = rng.normal(size=n) * 1e-3, rng.normal(size=n) * 1e-2
    u, ud = rng.normal(size=nv) * 1e-2, rng.normal(size=nv) * 1e-1
    on = (model.positions(t) >= 0) & (model.positions(t) <= sc.bridge.params.L)
    zd = ms.rhs_factory(on)(t, ms.state(q, qd, u, ud))
    qd_m, qdd_m, ud_m, udd_m = ms.split(zd)
    M, C, K, Q = model.assemble(t)
    acc = np.linalg.solve(M, Q - C @ np.r_[qd, ud] - K @ np.r_[q, u])
    np.testing.assert_allclose(qd_m, qd, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(np.r_[qdd_m, udd_m], acc, rtol=1e-9,
                               atol=1e-10 * np.abs(acc).max())


@pytest.mark.parametrize("opts", [
    dict(options={"gravity": True, "convective_terms": True}),
    dict(bridge=dict(support="clamped-clamped", basis="cosine", n_modes=5),
         road={"profile": "sine", "y0": 0.01, "Lr": 3.0}),
])
@pytest.mark.parametrize("t", [0.2, 2.95])
def test_jacobian_matches_finite_differences(opts, t):
    sc = scenario(time={"t_end": 3.5}, vehicle=dict(c1=1000.0, c2=700.0), **opts)
    model = sc.model
    ms = ModalSystem(model)
    on = (model.positions(t) >= 0) & (model.positions(t) <= sc.bridge.params.L)
    f, jac = ms.rhs_factory(on), ms.jacobian_factory(on)
    z = np.random.default_rng(3).normal(size=2 * ms.N) * 1e-2
    J = jac(t, z)
    # the system is linear: columns of J are exact differences f(z + e_i) - f(z)
    f0 = f(t, z)
    Jd = np.column_stack([f(t, z + e) - f0 for e in np.eye(2 * ms.N)])
    np.testing.assert_allclose(J, Jd, rtol=1e-7, atol=1e-7 * np.abs(Jd).max())
