"""The shared RK4 step: order of accuracy, retraction, and the sensitivity identity."""

import numpy as np

from parallel_lqr.integration import rk4_step


def test_rk4_step_is_fourth_order_on_a_linear_system():
    a = np.array([[0.0, 1.0], [-4.0, -0.3]])
    x0 = np.array([1.0, 0.0])
    w, v = np.linalg.eig(a)
    exact = (v @ np.diag(np.exp(w * 1.0)) @ np.linalg.solve(v, x0)).real
    errors = []
    for n in (20, 40):
        x, h = x0, 1.0 / n
        for k in range(n):
            x = rk4_step(lambda t, y: a @ y, k * h, x, h)
        errors.append(np.linalg.norm(x - exact))
    assert 14.0 < errors[0] / errors[1] < 18.0  # 2^4 = 16


def test_rk4_step_passes_time_to_the_stages():
    # x_dot = 3 t^2: RK4 is exact for cubics in t
    x = rk4_step(lambda t, y: np.array([3.0 * t**2]), 0.5, np.array([0.125]), 0.25)
    assert abs(x[0] - 0.75**3) < 1e-15


def test_rk4_step_moves_through_the_retraction():
    # a rotation angle kept in [-pi, pi) by its retraction
    def wrap(theta, d):
        return (theta + d + np.pi) % (2 * np.pi) - np.pi

    x = rk4_step(lambda t, y: np.array([1.0]), 0.0, np.array([3.0]), 0.5, add=wrap)
    assert abs(x[0] - (3.5 - 2 * np.pi)) < 1e-14


def test_rk4_on_the_variational_equation_is_the_derivative_of_the_step():
    def f(t, y):
        return np.array([y[1], -np.sin(y[0]) + 0.1 * t])

    def jac(y):
        return np.array([[0.0, 1.0], [-np.cos(y[0]), 0.0]])

    def f_aug(t, z):
        y, s = z[:2], z[2:].reshape(2, 2)
        return np.concatenate([f(t, y), (jac(y) @ s).ravel()])

    x0, h = np.array([0.7, -0.2]), 0.05
    z = rk4_step(f_aug, 0.0, np.concatenate([x0, np.eye(2).ravel()]), h)
    eps = 1e-6
    fd = np.column_stack(
        [
            (rk4_step(f, 0.0, x0 + eps * e, h) - rk4_step(f, 0.0, x0 - eps * e, h)) / (2 * eps)
            for e in np.eye(2)
        ]
    )
    assert np.allclose(z[2:].reshape(2, 2), fd, atol=1e-9)
