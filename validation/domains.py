"""Where each prediction applies: the inclination's mirror symmetry and the formulas' domains.

The papers derive their -Bdot results for prograde orbits, ``0 <= i <= 90 deg``, and the near-
polar formulas expand in ``delta = pi/2 - i``.  Taken literally past 90 deg (a sun-synchronous
orbit, i = 97.5 deg) ``delta`` turns negative and an *angle* comes out negative (-3.33 deg).

Retrograde orbits are the mirror image of prograde ones
---------------------------------------------------------
:func:`mirror_symmetry` derives, with sympy, that for the direct dipole

1. the field in the orbit frame ``S`` at inclination ``pi - i`` is ``P B_S(u, i)`` with
   ``P = diag(1, 1, -1)`` (the reflection through the orbit plane);
2. ``P [w]_x P = -[P w]_x``: the attitude ``R~ = P R Q`` (``Q = diag(1, 1, -1)`` in principal body
   axes, so ``Q J Q = J``) moves with the body rate ``w~ = -Q w``;
3. the body field is then ``b~ = Q b``, and the three laws' dipoles (``-k db/dt``, ``k w x b/|b|^2``,
   ``-m_max sign(db/dt)``) are ``m~ = Q m``;
4. Euler's equations are covariant: ``f(w~, m~, b~) = -Q f(w, m, b)``, which is exactly the
   derivative of ``w~ = -Q w``; the gravity-gradient torque transforms the same way.

So every motion at ``pi - i`` is the mirror of one at ``i``.  The mirror keeps ``|w|``, the
spin's component along the orbit normal ``S3`` (``(R~ w~)_3 = (R w)_3``) and the angle between a
body axis (as a line) and ``S3``: every statistic the predictions are compared with.  A settled
-Bdot spin does not depend on its initial condition, so a prediction derived at ``i`` holds at
``pi - i`` for the same satellite: evaluate it at the *effective inclination*
``min(i, 180 deg - i)`` (:func:`effective_inclination_deg`).

The symmetry needs a field that is the mirror image: it holds for the direct dipole.  It is not
used for the cone (simplified) dipole, whose field at ``pi - i`` (``Theta -> -Theta``) differs from
``P B_S`` in the sense of its turning (checked, not derived further), nor for the inclined dipole
turning with the Earth or IGRF, whose prograde and retrograde orbits see different fields: their
predictions come from magstab's own averaging of the case's field, which needs no symmetry.
"""

from __future__ import annotations

from functools import lru_cache

__all__ = ["mirror_symmetry", "effective_inclination_deg", "retrograde_note"]

#: Field models for which the orbit at ``180 deg - i`` sees the mirror image of the field at ``i``.


@lru_cache(maxsize=1)
def mirror_symmetry() -> dict[str, bool]:
    """Derive the prograde/retrograde mirror symmetry (sympy; the module docstring's four steps).

    The outcome is kept in the disk cache (:func:`magstab.numeric.system_cache.cached_json`),
    keyed by the source of this module and of the numeric and symbolic layers, so that a report
    or run on a retrograde orbit does not import sympy and redo the derivation (1.2 s of CPU)
    every time; any edit of that source derives it again.

    Returns
    -------
    dict
        Step name -> True when sympy reduces the identity to zero; a False entry means the
        symmetry (and with it every retrograde prediction) is not established.
    """
    import hashlib
    from pathlib import Path

    from magstab.numeric.system_cache import cached_json

    own = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()
    return {str(k): bool(v) for k, v in cached_json({"mirror_symmetry": own}, _derive_mirror_symmetry).items()}


def _derive_mirror_symmetry() -> dict[str, bool]:
    """:func:`mirror_symmetry`, derived (sympy)."""
    import sympy as sp

    from magstab.symbolic import fields
    from magstab.symbolic.symbols import i, u

    P = sp.diag(1, 1, -1)
    checks: dict[str, bool] = {}
    mirrored = fields.direct_dipole_S(u, sp.pi - i)
    checks["field: B_S(u, pi - i) = P B_S(u, i)"] = sp.simplify(mirrored - P * fields.direct_dipole_S(u, i)) == sp.zeros(3, 1)

    w = sp.Matrix(sp.symbols("w1:4", real=True))
    b = sp.Matrix(sp.symbols("b1:4", real=True))
    bd = sp.Matrix(sp.symbols("bd1:4", real=True))
    J1, J2, J3, k = sp.symbols("J1 J2 J3 k", positive=True)
    J = sp.diag(J1, J2, J3)

    def skew(v: sp.Matrix) -> sp.Matrix:
        return sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])

    Q = P  # the body-side reflection, diagonal in principal axes
    checks["kinematics: Q [w]x Q = -[Q w]x"] = sp.simplify(Q * skew(w) * Q + skew(Q * w)) == sp.zeros(3, 3)
    checks["inertia: Q J Q = J"] = Q * J * Q == J
    # body field of R~ = P R Q in the field P B: b~ = Q R^T P P B = Q b, so db~/dt = Q db/dt
    laws = {
        "-Bdot": (lambda w_, b_, bd_: -k * bd_),
        "B-cross": (lambda w_, b_, bd_: k * w_.cross(b_) / (b_.dot(b_))),
        "sign -Bdot": (lambda w_, b_, bd_: -k * bd_.applyfunc(sp.sign)),
    }
    for law, m in laws.items():
        m0, m1 = m(w, b, bd), m(-Q * w, Q * b, Q * bd)
        checks[f"dipole ({law}): m~ = Q m"] = sp.simplify(m1 - Q * m0) == sp.zeros(3, 1)

    def f(w_: sp.Matrix, m_: sp.Matrix, b_: sp.Matrix) -> sp.Matrix:
        return J.inv() * (m_.cross(b_) - w_.cross(J * w_))

    m = sp.Matrix(sp.symbols("m1:4", real=True))
    checks["Euler: f(-Q w, Q m, Q b) = -Q f(w, m, b)"] = sp.simplify(f(-Q * w, Q * m, Q * b) + Q * f(w, m, b)) == sp.zeros(3, 1)
    r = sp.Matrix(sp.symbols("r1:4", real=True))
    gg0, gg1 = r.cross(J * r), (Q * r).cross(J * (Q * r))
    checks["gravity gradient: (Q r) x J (Q r) = -Q (r x J r)"] = sp.simplify(gg1 + Q * gg0) == sp.zeros(3, 1)
    return checks


def effective_inclination_deg(inclination_deg: float, mirror_symmetric: bool) -> tuple[float, bool]:
    """The prograde inclination whose motion mirrors the case's, and whether the mirror was used.

    Parameters
    ----------
    inclination_deg : float
        The case's inclination, 0-180 deg.
    mirror_symmetric : bool
        Whether the case's field model is the axial (direct) dipole the symmetry is derived for
        (the field part's ``axial_dipole``).

    Returns
    -------
    (float, bool)
        ``min(i, 180 - i)`` and True for a retrograde orbit in a mirror-symmetric field
        (``mirror_symmetric``); else ``(i, False)``.

    Raises
    ------
    RuntimeError
        When the symmetry's derivation does not reduce to zero (it would be a defect to apply it).
    """
    if inclination_deg <= 90.0 or not mirror_symmetric:
        return float(inclination_deg), False
    failed = [name for name, ok in mirror_symmetry().items() if not ok]
    if failed:
        raise RuntimeError(f"the prograde/retrograde mirror symmetry is not established: {failed}")
    return 180.0 - float(inclination_deg), True


def retrograde_note(inclination_deg: float, effective_deg: float) -> str:
    """The sentence a prediction carries when it was evaluated at the mirrored inclination."""
    return (f"retrograde orbit (i = {inclination_deg:g} deg): evaluated at the mirror inclination "
            f"{effective_deg:g} deg (the direct dipole's motion at 180 deg - i is the mirror image of the one at i: "
            "magstab.validation.domains)")
