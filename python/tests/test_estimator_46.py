"""Estimator (46)/(61): against the paper's own derivation (48) -- with law (30), the
measured states and the exact acceleration, (46) integrates to (49) -- and, with every
input held, against the closed form of its linear ODE built from the paper's D0, C0, G0
(scipy's expm), with yd unlike qd (the (61) wiring: the model at the estimates, the
velocity measured)."""
import json

import numpy as np
import pytest
import scipy.linalg

import blocksim

# The paper's nominal two-link model (section 7; SCENARIOS.md).
M1, L1, LC1, I1, M2, LC2, I2, G = 10.0, 1.0, 0.5, 10.0 / 12, 5.0, 0.5, 5.0 / 12, 9.81


def model(q, qd):
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    D = np.array([[M1 * LC1**2 + M2 * (L1**2 + LC2**2 + 2 * L1 * LC2 * c2) + I1 + I2, M2 * (LC2**2 + L1 * LC2 * c2) + I2],
                  [M2 * (LC2**2 + L1 * LC2 * c2) + I2, M2 * LC2**2 + I2]])
    h = M2 * L1 * LC2 * s2
    C = np.array([[-h * qd[1], -(qd[0] + qd[1]) * h], [h * qd[0], 0.0]])
    Gv = np.array([(M1 * LC1 + M2 * L1) * G * np.cos(q[0]) + M2 * LC2 * G * np.cos(q[0] + q[1]),
                   M2 * LC2 * G * np.cos(q[0] + q[1])])
    return D, C, Gv


def test_held_inputs_give_the_closed_form():
    q, qd, yd, ydd, u = [0.3, -0.7], [1.2, -0.4], [-0.5, 2.0], [3.0, -1.0], [40.0, 15.0]
    L = np.array([100.0, 60.0])
    consts = [("q", q), ("qd", qd), ("yd", yd), ("ydd", ydd), ("u", u)]
    d = {"name": "e46", "blocks": [{"name": n, "type": "constant", "params": {"value": v}} for n, v in consts] +
         [{"name": "est", "type": "uncertainty_estimator_46", "params": {"L": list(L)}}],
         "connections": [{"from": n + ".y", "to": "est." + n} for n, _ in consts], "log": ["est.eta_hat"],
         "simulation": {"t_final": 0.01, "rtol": 1e-12, "atol": 1e-14, "output_interval": 0.001}}
    r = blocksim.loads(json.dumps(d)).run()
    assert r.complete, r.reason
    D, C, Gv = model(np.array(q), np.array(qd))
    Dinv = np.linalg.inv(D)
    A = np.diag(L) @ Dinv                                     # eta' = a - A eta
    a = L * (np.array(ydd) + Dinv @ (C @ np.array(yd) + Gv - np.array(u)))
    for t, eta in zip(r.t, r["est.eta_hat"]):
        expected = (np.eye(2) - scipy.linalg.expm(-A * t)) @ np.linalg.solve(A, a)
        assert np.allclose(eta, expected, rtol=1e-8, atol=1e-10), (t, eta, expected)


def loop(events=True):
    """Law (30) (nmpc_law) on the measured states with estimator (49) in the loop, and (46)
    beside it on the same signals, fed the plant's exact acceleration."""
    return {"name": "e46_vs_49", "blocks": [
        {"name": "ref", "type": "reference", "params": {"kind": "cosine", "a": [1.0, 0.5], "w": [1.0, 2.0]}},
        {"name": "disturbance", "type": "piecewise_constant",
         "params": {"times": [0.5, 4.0], "values": [[10.0, 10.0], [0.0, 0.0]], "initial": [0.0, 0.0]}},
        {"name": "plant", "type": "two_link_arm"},
        {"name": "law", "type": "nmpc_law"},
        {"name": "e49", "type": "uncertainty_estimator_49", "params": {"L": 100.0}},
        {"name": "e46", "type": "uncertainty_estimator_46", "params": {"L": 100.0}}],
        "connections": [
            {"from": "law.u", "to": ["plant.u", "e46.u"]}, {"from": "disturbance.y", "to": "plant.b"},
            {"from": "plant.y", "to": ["law.q", "e49.q", "e46.q"]},
            {"from": "plant.qd", "to": ["law.qd", "e49.qd", "e46.qd", "e46.yd"]},
            {"from": "plant.qdd", "to": "e46.ydd"},
            {"from": "ref.yr", "to": ["law.yr", "e49.yr"]}, {"from": "ref.yrd", "to": ["law.yrd", "e49.yrd"]},
            {"from": "ref.yrdd", "to": "law.yrdd"}, {"from": "e49.eta_hat", "to": "law.eta"}],
        "log": ["e49.eta_hat", "e46.eta_hat", "plant.y"],
        "simulation": {"t_final": 5.0, "rtol": 1e-10, "atol": 1e-12, "output_interval": 0.01}}


def test_46_integrates_to_49_with_law_30():
    r = blocksim.loads(json.dumps(loop())).run()
    assert r.complete, r.reason
    e46, e49 = r["e46.eta_hat"], r["e49.eta_hat"]
    assert np.max(np.abs(e49)) > 9.0  # the disturbance (10 N m from 0.5 s to 4 s) is estimated
    assert np.max(np.abs(e46 - e49)) < 1e-5 * np.max(np.abs(e49)), np.max(np.abs(e46 - e49))


def test_a_wrong_acceleration_breaks_the_equality():
    """The check can fail: the velocity in place of the acceleration is not (48)."""
    d = loop()
    for c in d["connections"]:
        if c["from"] == "plant.qdd":
            c["from"] = "plant.qd"
    r = blocksim.loads(json.dumps(d)).run()
    assert np.max(np.abs(r["e46.eta_hat"] - r["e49.eta_hat"])) > 1e-2 * np.max(np.abs(r["e49.eta_hat"]))
