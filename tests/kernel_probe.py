"""The compiled kernel evaluated at one point, for the tests that check it against the numpy
homes of its equations (``reference``, ``disturbance_observer``, ``model``).

Test routes, not package API: they call the kernel's public evaluators
(:func:`jibcrane_core.mathematics.simulate.rhs.eval_rhs`, ``eval_acc``) on a packed scenario.
"""

import numpy as np

from jibcrane_core.mathematics.simulate import check_plant
from jibcrane_core.mathematics.simulate.layout import N_STATE
from jibcrane_core.mathematics.simulate.rhs import eval_acc, eval_rhs


def closed_loop_rhs(params, scenario, t, state, mode=1):
    """The compiled kernel's right-hand side at one point (``rhs.eval_rhs``).

    Returns ``(d state / dt (N_STATE,), {"u", "u_ad", "friction", "l", "l_d", "l_dd",
    "d_hat"})``.
    """
    sp = scenario.pack(params)
    s = np.ascontiguousarray(np.asarray(state, dtype=float).reshape(N_STATE))
    ds = np.zeros(N_STATE)
    u, u_ad, Fn, l, ld, ldd, d_hat = eval_rhs(float(t), s, sp, int(mode), ds)
    return ds, {"u": u, "u_ad": u_ad, "friction": Fn, "l": l, "l_d": ld, "l_dd": ldd,
                "d_hat": d_hat}


def plant_accelerations(params, plant, q, qd, theta, force):
    """``q''`` of the compiled kernel's plant (``"linear"`` eq. (25) or ``"nonlinear"``),
    vectorised (``rhs.eval_acc``)."""
    check_plant("plant", plant)
    gam, gd, l, ld, ldd, f = (np.ascontiguousarray(np.ravel(a), dtype=float) for a in
                              np.broadcast_arrays(q[1], qd[1], *theta, force))
    out = np.empty((2, gam.size))
    eval_acc(plant == "nonlinear", params.m_j, params.m_p, params.g, gam, gd, l, ld, ldd, f,
             out)
    return out
