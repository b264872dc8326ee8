"""Test helpers shared by several test modules (imported as ``helpers``)."""
import numpy as np


class ScriptedRng:
    """Stands in for a numpy Generator: scripted uniforms and integers, fails if over-drawn.

    ``random()`` returns the next uniform, ``random(size)`` the next ``size`` of them as an
    array; ``integers(n)`` returns the next scripted integer (checked to lie in 0..n-1).
    """

    def __init__(self, uniforms, integers=()):
        self.uniforms = list(uniforms)
        self.ints = list(integers)

    def random(self, size=None):
        if size is None:
            return self.uniforms.pop(0)
        return np.array([self.uniforms.pop(0) for _ in range(size)])

    def integers(self, n):
        value = self.ints.pop(0)
        assert 0 <= value < n
        return value


def finite_difference_gradient(f, theta, eps=1e-6):
    """Return the central finite-difference gradient of scalar ``f()`` w.r.t. array ``theta``.

    ``theta`` is perturbed in place, one entry at a time, and restored.
    """
    grad = np.zeros_like(theta, dtype=np.float64)
    flat, g = theta.reshape(-1), grad.reshape(-1)
    for k in range(flat.size):
        saved = flat[k]
        flat[k] = saved + eps
        up = f()
        flat[k] = saved - eps
        down = f()
        flat[k] = saved
        g[k] = (up - down) / (2 * eps)
    return grad
