"""Fixed points and Jacobians of return maps (generic, no walker inside).

A return map is any function ``P(z) -> z_next`` of a vector ``z``.
:func:`jacobian` differentiates it by central differences and *checks
convergence over the difference step*: it evaluates the Jacobian at ``h`` and
``h/4`` and reports the largest change relative to the largest entry, so a
caller can see (and a test can assert) that the step is in the range where
truncation and round-off errors are both small.  :func:`newton` finds a fixed
point ``P(z) = z`` with that Jacobian.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DiscwalkerError


class ReturnMapError(DiscwalkerError):
    """The return map could not be evaluated (the robot fell during a step)."""

    exit_code = 1


@dataclass(frozen=True)
class JacobianEstimate:
    """``J`` (central differences at ``h``) and ``rel_change``: the largest
    entry-wise change between steps ``h`` and ``h/4`` relative to the largest
    entry of ``J`` (a convergence check over the difference step)."""

    J: np.ndarray
    h: float
    rel_change: float


def _central(P, z, h, scale):
    n = z.size
    cols = []
    for j in range(n):
        e = np.zeros(n)
        e[j] = h * scale[j]
        cols.append((P(z + e) - P(z - e)) / (2 * e[j]))
    return np.column_stack(cols)


def jacobian(P, z, h: float = 1e-6, scale=None) -> JacobianEstimate:
    """Central-difference Jacobian of ``P`` at ``z`` with a step-convergence check.

    ``scale`` (per component, default 1) sets the perturbation size of each
    component: ``h * scale[j]``.
    """
    z = np.asarray(z, dtype=float)
    scale = np.ones(z.size) if scale is None else np.asarray(scale, dtype=float)
    J1 = _central(P, z, h, scale)
    J2 = _central(P, z, h / 4, scale)
    big = max(np.abs(J1).max(), 1e-300)
    return JacobianEstimate(J=J2, h=h / 4, rel_change=float(np.abs(J1 - J2).max() / big))


@dataclass(frozen=True)
class FixedPoint:
    """``z`` with ``|P(z) - z| = residual``, the Jacobian there and its
    eigenvalues (sorted by decreasing modulus); ``iterations`` of Newton."""

    z: np.ndarray
    residual: float
    jacobian: JacobianEstimate
    eigenvalues: np.ndarray
    iterations: int

    @property
    def spectral_radius(self) -> float:
        return float(np.abs(self.eigenvalues).max())

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    def __repr__(self) -> str:
        return (
            f"FixedPoint(residual={self.residual:.2e}, spectral_radius="
            f"{self.spectral_radius:.4f}, eigenvalues=[{eigenvalue_text(self.eigenvalues)}])"
        )


def eigenvalue_text(ev) -> str:
    """Eigenvalues as ``+0.1105+0.0000j, ...`` (4 decimals)."""
    return ", ".join(f"{e.real:+.4f}{e.imag:+.4f}j" for e in np.asarray(ev, dtype=complex))


def eig_sorted(J: np.ndarray) -> np.ndarray:
    """Eigenvalues of ``J`` sorted by decreasing modulus."""
    ev = np.linalg.eigvals(J)
    return ev[np.argsort(-np.abs(ev), kind="stable")]


def newton(
    P, z0, *, tol: float = 1e-10, max_iter: int = 30, h: float = 1e-6, scale=None
) -> FixedPoint:
    """Newton's method on ``P(z) - z`` with finite-difference Jacobians.

    Stops when ``max |P(z) - z| <= tol``; raises :class:`ReturnMapError` when
    it does not converge (the message gives the last residual).
    """
    z = np.asarray(z0, dtype=float).copy()
    res = np.inf
    for it in range(max_iter + 1):
        r = P(z) - z
        res = float(np.abs(r).max())
        if res <= tol:
            jac = jacobian(P, z, h, scale)
            return FixedPoint(
                z=z, residual=res, jacobian=jac, eigenvalues=eig_sorted(jac.J), iterations=it
            )
        if it == max_iter:
            break
        J = jacobian(P, z, h, scale).J
        dz = np.linalg.solve(J - np.eye(z.size), -r)
        # damp steps that would leave the basin of the return map
        lam = 1.0
        while lam > 1e-3:
            try:
                znew = z + lam * dz
                if np.abs(P(znew) - znew).max() < res or lam < 0.1:
                    break
            except ReturnMapError:
                pass
            lam /= 2
        z = z + lam * dz
    raise ReturnMapError(
        f"Newton on the return map did not converge: residual {res:.3g} after {max_iter} "
        "iterations; start closer to the limit cycle"
    )
