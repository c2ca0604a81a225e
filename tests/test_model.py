"""Tests of the model layer: eq. (25), the descriptor form (28)-(30), eq. (33), Lagrange EOM."""

import numpy as np
import pytest
import scipy.linalg
from numpy.testing import assert_allclose

from jibcrane_core.mathematics import model
from jibcrane_core.mathematics.model import CraneParameters, UncertaintyBox
from jibcrane_core.mathematics.printed import PAPER_K


TEST_GAIN = np.array([3.0, -2.0, 1.5, 0.5, -1.0])
PLANTS = [CraneParameters(), CraneParameters(6.0, 1.0, 40.0), CraneParameters(1.2, 0.7, 3.0, 9.80665)]


@pytest.mark.parametrize("plant", PLANTS, ids=["default", "heavy", "light"])
def test_descriptor_eigenvalues_equal_reduced_model_at_every_vertex(plant, box):
    # Finite generalised eigenvalues of (A~_d, E~_d) = eigenvalues of the 5-state model.
    assert box.vertices.shape == (8, 3)
    for theta in box.vertices:
        E_d, A_d, _ = model.descriptor_matrices(plant, theta)
        w = scipy.linalg.eigvals(A_d, E_d)
        assert np.isfinite(w).sum() == model.N_AUG  # 2 infinite modes from the algebraic rows
        assert model.descriptor_eigenvalue_mismatch(plant, theta) <= 1e-9
        # closed loop with an arbitrary gain: exercises the integrator row too
        assert model.descriptor_eigenvalue_mismatch(plant, theta, K=TEST_GAIN) <= 1e-9


def test_eliminating_algebraic_rows_gives_reduced_model(params, rng):
    box = UncertaintyBox()
    lo, hi = box.bounds.T
    for _ in range(20):
        theta = lo + (hi - lo) * rng.random(3)
        A5, B5 = model.augmented_from_descriptor(*model.descriptor_matrices(params, theta))
        A, B, _, _ = model.augmented_state_space(params, theta)
        assert_allclose(A5, A, rtol=1e-12, atol=1e-12)
        assert_allclose(B5, B, rtol=1e-12, atol=1e-12)
        assert model.elimination_error(params, theta) <= 1e-12  # the same, as one number


def test_affine_split_reconstructs_descriptor_exactly(params, rng):
    E0, A0, A_i, B0 = model.descriptor_affine_terms(params)
    for _ in range(50):
        theta = rng.normal(size=3) * [0.5, 0.3, 2.0] + [0.4, 0.0, 0.0]
        theta[0] = abs(theta[0]) + 0.05
        E_d, A_d, B_d = model.descriptor_matrices(params, theta)
        assert_allclose(A0 + np.tensordot(theta, A_i, axes=1), A_d, rtol=0, atol=1e-14)
        assert_allclose(E0, E_d, rtol=0, atol=0)
        assert_allclose(B0, B_d, rtol=0, atol=0)


def test_descriptor_row3_typo_is_fixed(params):
    # d/dt xi' = xi'' (column 6), d/dt gamma' = gamma'' (column 7): eq. (28) prints both in 7.
    _, A_d, _ = model.descriptor_matrices(params, (0.4, 0.0, 0.0))
    assert_allclose(A_d[2], np.eye(7)[5])
    assert_allclose(A_d[3], np.eye(7)[6])


def test_reduced_model_is_eq33_with_M_equal_mj_minus_mp(params):
    l = 0.35
    A_s, B_s = model.plant_state_space(params, (l, 0.0, 0.0))
    M = params.m_j - params.m_p
    g = params.g
    expected_A = np.array([
        [0, 0, 1, 0], [0, 0, 0, 1],
        [0, -params.m_p * g / M, 0, 0], [0, -params.m_j * g / (M * l), 0, 0],
    ])
    expected_B = np.array([[0], [0], [params.k_t / M], [params.k_t / (M * l)]])
    assert_allclose(A_s, expected_A, rtol=1e-14)
    assert_allclose(B_s, expected_B, rtol=1e-14)
    # Open-loop swing: +-j * pendulum_frequency.
    w = np.linalg.eigvals(A_s)
    assert_allclose(np.sort(np.abs(w.imag))[-1], model.pendulum_frequency(params, l), rtol=1e-12)


def _nonlinear_first_order(params, x, theta, u):
    """x = [xi, gamma, xi', gamma'] -> x' with force k_t u (no friction)."""
    qdd = model.nonlinear_accelerations(params, x[:2], x[2:], theta, params.k_t * u)
    return np.concatenate([x[2:], qdd])


def test_nonlinear_equations_linearise_to_eq25(params, rng):
    # Central differences of the Lagrange equations about gamma = gamma' = 0 (any xi, xi')
    # equal E(l)^-1 applied to eq. (25) at random (l, l', l'').
    for _ in range(10):
        theta = np.array([rng.uniform(0.1, 0.7), rng.uniform(-0.26, 0.26), rng.uniform(-2.0, 2.0)])
        x0 = np.array([rng.normal(), 0.0, rng.normal(), 0.0])
        A_fd, B_fd = model.nonlinear_jacobian(params, theta, x0)
        A_s, B_s = model.plant_state_space(params, theta)
        assert_allclose(A_fd, A_s, rtol=1e-6, atol=1e-6)
        assert_allclose(B_fd, B_s, rtol=1e-6, atol=1e-6)
        assert model.linearisation_error(params, theta, x0) < 1e-6


def test_nonlinear_equations_conserve_energy_for_fixed_rope(params):
    # With l fixed and no force, T + V is constant: an independent check of the Lagrangian.
    from scipy.integrate import solve_ivp

    l = 0.5
    theta = (l, 0.0, 0.0)
    M, m_p, g = params.trolley_mass, params.m_p, params.g

    def energy(x):
        xi_d, gam, gam_d = x[2], x[1], x[3]
        vx = xi_d - l * gam_d * np.cos(gam)
        vy = l * gam_d * np.sin(gam)
        return 0.5 * M * xi_d**2 + 0.5 * m_p * (vx**2 + vy**2) - m_p * g * l * np.cos(gam)

    x0 = np.array([0.0, 0.8, 0.1, 0.0])
    sol = solve_ivp(lambda t, x: _nonlinear_first_order(params, x, theta, 0.0), (0, 5), x0,
                    rtol=1e-11, atol=1e-12)
    energies = np.array([energy(x) for x in sol.y.T])
    assert_allclose(energies, energies[0], rtol=0, atol=1e-7)


def test_vertices_and_frozen_box():
    box = UncertaintyBox()
    assert_allclose(np.unique(box.vertices[:, 0]), [0.1, 0.7])
    assert_allclose(np.unique(box.vertices[:, 1]), [-0.2609, 0.2609])
    assert_allclose(np.unique(box.vertices[:, 2]), [-2.0218, 2.0218])
    frozen = UncertaintyBox.frozen(0.3)
    assert frozen.vertices.shape == (1, 3)
    assert_allclose(frozen.vertices[0], [0.3, 0.0, 0.0])
    assert box.grid(20).shape == (8000, 3)
    assert box.contains(box.grid(5)).all()
    assert not box.contains([0.05, 0.0, 0.0])


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(m_p=0.0), "m_p"),
        (dict(m_p=-1.0), "m_p"),
        (dict(m_j=1.0, m_p=1.0), "m_j"),
        (dict(m_j=0.5, m_p=1.0), "m_j"),
        (dict(k_t=0.0), "k_t"),
        (dict(g=float("nan")), "g"),
        (dict(m_j=float("nan")), "m_j"),
        (dict(k_t="25"), "k_t"),
    ],
)
def test_bad_plant_parameters_name_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=rf"^{name}"):
        CraneParameters(**kwargs)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(l_bounds=(0.0, 0.7)), "l_bounds"),
        (dict(l_bounds=(-0.1, 0.7)), "l_bounds"),
        (dict(l_bounds=(0.7, 0.1)), "l_bounds"),
        (dict(ld_bounds=(0.3, -0.3)), "ld_bounds"),
        (dict(ldd_bounds=(0.0, float("nan"))), "ldd_bounds"),
        (dict(ldd_bounds=(1.0,)), "ldd_bounds"),
    ],
)
def test_bad_box_names_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=rf"^{name}"):
        UncertaintyBox(**kwargs)


def test_theta_outside_model_domain_is_rejected(params):
    with pytest.raises(ValueError, match="^l must be > 0"):
        model.descriptor_matrices(params, (0.0, 0.0, 0.0))


def _flip(monkeypatch, name, mutate):
    original = getattr(model, name)

    def flipped(*args, **kwargs):
        return mutate(*[np.array(m, copy=True) for m in original(*args, **kwargs)])

    monkeypatch.setattr(model, name, flipped)


def _neg_entry(i, j, which):
    def mutate(*mats):
        mats[which][i, j] *= -1
        return tuple(mats)
    return mutate


@pytest.mark.parametrize(
    "name, mutate, check",
    [
        # sign of 2 m_p l' in F: the linearisation check must see it
        ("mechanical_matrices", _neg_entry(0, 1, 1), "linearisation"),
        # sign of m_p l'' in G
        ("mechanical_matrices", _neg_entry(0, 1, 2), "linearisation"),
        # sign of m_p g
        ("mechanical_matrices", _neg_entry(1, 1, 2), "linearisation"),
        # sign of one descriptor coefficient of l'
        ("descriptor_affine_terms", lambda E, A0, Ai, B: (E, A0, Ai * [[[1]], [[-1]], [[1]]], B), "affine"),
        # the output row of the descriptor form
        ("descriptor_matrices", _neg_entry(4, 1, 1), "eigen"),
        # sign of 2 m_p l' in the first algebraic row: the eliminated form must differ
        ("descriptor_matrices", _neg_entry(5, 3, 1), "elimination"),
    ],
)
def test_planted_sign_flip_is_detected(monkeypatch, params, box, name, mutate, check):
    _flip(monkeypatch, name, mutate)
    theta = box.vertices[-1]  # l = 0.7, l' > 0, l'' > 0: every term active
    errors = {
        "linearisation": lambda: model.linearisation_error(params, theta),
        "affine": lambda: model.affine_split_error(params, theta),
        "eigen": lambda: model.descriptor_eigenvalue_mismatch(params, theta, K=TEST_GAIN),
        "elimination": lambda: model.elimination_error(params, theta),
    }
    # the checks' tolerances are 1e-9 (1e-6 for the finite differences): a planted sign
    # flip must stand out above them by orders of magnitude
    assert errors[check]() > 1e-5


@pytest.mark.parametrize("plant, box", [
    # a 2.5-tonne crane with a 70-m rope (its loop's eigenvectors far from orthogonal)
    (CraneParameters(2500.0, 1000.0, 2.5e4), UncertaintyBox((1.0, 70.0), (-2.6, 2.6), (-2.0, 2.0))),
    # the default crane in millimetres (g = 9810 mm/s², k_t in kg mm/(s² A))
    (CraneParameters(2.5, 1.0, 2.5e4, 9810.0),
     UncertaintyBox((100.0, 700.0), (-260.9, 260.9), (-2021.8, 2021.8))),
    # a very wide box on the default crane
    (CraneParameters(), UncertaintyBox((0.01, 10.0), (-5.0, 5.0), (-50.0, 50.0))),
], ids=["heavy-crane", "millimetres", "wide-box"])
def test_model_form_checks_meet_one_tolerance_on_any_crane_and_units(plant, box):
    # the relative checks that chapter 1 compares with fixed tolerances: a scale-free
    # difference meets them on a crane or a unit system three decades from the default
    gain = PAPER_K  # eq. (32)
    for theta in box.vertices:
        assert model.linearisation_error(plant, theta) < 1e-6
        assert model.affine_split_error(plant, theta) < 1e-12
        assert model.elimination_error(plant, theta) < 1e-9
        assert model.descriptor_eigenvalue_mismatch(plant, theta) < 1e-9
        assert model.descriptor_eigenvalue_mismatch(plant, theta, K=gain) < 1e-9


def test_stacked_theta_gives_the_single_theta_matrices_bit_for_bit(rng):
    """Rows theta (N, 3): each matrix of the stack equals the one of its row alone (the
    per-row loop), bit for bit, on several plants and rope states."""
    plants = [CraneParameters(), CraneParameters(5.0, 2.0, 40.0),
              CraneParameters(3.1, 0.7, 18.0, 9.7)]
    thetas = np.column_stack([rng.uniform(0.05, 1.2, 9), rng.uniform(-0.3, 0.3, 9),
                              rng.uniform(-2.0, 2.0, 9)])
    thetas[0, 1:] = 0.0  # a frozen rope too
    for params in plants:
        for name in ("mechanical_matrices", "plant_state_space", "augmented_state_space"):
            stacked = getattr(model, name)(params, thetas)
            for i, theta in enumerate(thetas):
                single = getattr(model, name)(params, tuple(theta))
                for s, m in zip(stacked, single):
                    assert s.shape == (len(thetas),) + m.shape and m.ndim == 2
                    assert np.array_equal(s[i], m)


@pytest.mark.parametrize("theta, message", [
    ([[0.3, 0.0, 0.0], [0.0, 0.1, 0.0]], "^l must be > 0, got 0.0"),
    ([[0.3, 0.0, 0.0], [0.2, np.nan, 0.0]], "^l' must be finite, got nan"),
    ([[0.3, 0.0, np.inf]], "^l'' must be finite, got inf"),
    (np.zeros((2, 4)), "^theta must be"),
    ((0.3, 0.0), "^theta must be"),
])
def test_bad_stacked_theta_names_the_entry(params, theta, message):
    with pytest.raises(ValueError, match=message):
        model.augmented_state_space(params, theta)
