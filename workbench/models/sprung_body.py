"""Linear ride model of a rigid sprung body on ``k`` suspension corners (book Sec. 3.3, Eq. 3.85–3.106).

One physical thing: a rigid body (heave ``z`` of the CoG, optionally pitch ``θ``
and/or roll ``φ``) on ``k`` corners, each a vertical suspension spring ``k_s``
and damper ``c_s`` to an unsprung mass ``m_u`` on a vertical tyre spring
``k_t``, with an optional actuator force between body and wheel and anti-roll
bars coupling pairs of corners. Small motions, vertical forces, SI units,
angles in rad; gravity is not in the model (coordinates from the static
equilibrium). The quarter car (one corner, heave only), the pitch plane, the
roll plane and the full car of :mod:`~workbench.models.quarter_car`,
:mod:`~workbench.models.pitch_plane`, :mod:`~workbench.models.roll_plane` and
:mod:`~workbench.models.full_car` are parametrisations of it.

Axes and signs (ISO 8855: x forward, y left, z up; angles right-handed): roll
``φ > 0`` lifts the left side, pitch ``θ > 0`` lowers the nose. Corner ``i``
sits at ``(x_i, y_i)`` from the CoG, so the body point above it moves by
``z - x_i θ + y_i φ`` (the vertical part of ``(φ, θ, 0) × (x_i, y_i, 0)``).
With wheel displacements ``w_i`` and road elevations ``r_i`` (up)::

    suspension travel   s_i = z - x_i θ + y_i φ - w_i     (> 0: extension)
    tyre deflection     d_i = w_i - r_i                   (tyre load -k_t d_i > 0 in compression)
    V = ½ Σ k_s,i s_i² + ½ Σ k_t,i d_i² + ½ Σ_bars k_c (s_i - s_j)²,    D = ½ Σ c_s,i ṡ_i²

Lagrange's equations in ``q = (body DOFs, w_1 .. w_k)`` are
``M q̈ + C q̇ + K q = K_r r + K_u F`` with ``M = diag(m_s, [I_y], [I_x], m_u)``,
``s = G q``, ``K = Gᵀ K_s G + Sᵀ diag(k_t) S``, ``C = Gᵀ diag(c_s) G``,
``K_r = Sᵀ diag(k_t)`` and ``K_u = Gᵀ`` (``w = S q``; ``F_i`` up on the body, down
on the wheel, as :func:`workbench.models.quarter_car.actuated_state_space`).
Every matrix is a congruence of the element rates, so it is symmetric exactly.

An anti-roll bar is ``(i, j, k_c)``: a vertical **coupling rate** ``k_c`` (N/m)
between the travels of corners ``i`` and ``j``, force ``k_c (s_i - s_j)``; a
torsional bar ``k_φ`` (N m/rad of body roll relative to the wheels) across a
track ``w = |y_i - y_j|`` is ``k_c = k_φ / w²`` (:func:`coupling_rate`), as in
Jazar (2008), *Vehicle Dynamics: Theory and Application*, Springer.

The state spaces use relative coordinates ``x = (d, s, q̇)`` driven by road
*velocity*, so white road velocity gives finite covariances wherever the body
can follow the road (a rigid body on four or more corners cannot follow a
warped road: see :func:`actuated_state_space`).

Arguments: ``dofs`` is ``("heave",)``, ``("heave", "pitch")``, ``("heave",
"roll")`` or ``("heave", "pitch", "roll")``. Per-corner arguments (``x``, ``y``,
``ks``, ``cs``, ``mu``, ``kt``) are a list or tuple with one entry per corner,
a NumPy array whose *last* axis runs over the corners (batch axes lead), or a
CasADi vector; every entry and every scalar (``ms``, ``iy``, ``ix``, bar rates,
``seat``) is a float, a NumPy array (a population, broadcast together) or a
CasADi expression. Numeric values are checked (``ValueError``, one line naming
the argument): masses, inertias and stiffnesses finite and > 0, damping and bar
rates finite and >= 0, positions and seat finite.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from workbench.models import backend as bk
from workbench.models.checks import check_parameters

#: The body degrees of freedom a model may have, in coordinate order; ``heave`` is always one.
BODY_DOFS = ("heave", "pitch", "roll")
_RATES = {"heave": "heave_velocity", "pitch": "pitch_rate", "roll": "roll_rate"}
_INERTIAS = {"pitch": "iy", "roll": "ix"}
_PER_CORNER = ("x", "y", "ks", "cs", "mu", "kt")
_DOMAINS = {"ms": "positive", "iy": "positive", "ix": "positive", "ks": "positive", "mu": "positive",
            "kt": "positive", "cs": "non_negative", "x": "finite", "y": "finite"}


class Names(NamedTuple):
    """Names, in order, of the coordinates (of ``M``, ``C``, ``K``), states, inputs (passive and
    actuated) and outputs of a body (:func:`names`)."""

    coordinates: tuple[str, ...]
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    actuated_inputs: tuple[str, ...]
    outputs: tuple[str, ...]


# ------------------------------------------------------------------ validation
def _numeric(value: Any) -> Any:
    """A checked numeric value as a float or a float array (ints become floats); CasADi unchanged."""
    if bk.is_symbolic(value):
        return value
    v = np.asarray(value, dtype=float)
    return float(v) if v.ndim == 0 else v


def _check_dofs(dofs: Any) -> tuple[str, ...]:
    allowed = "a tuple of names from ('heave', 'pitch', 'roll') in that order, with 'heave'"
    if isinstance(dofs, str) or not isinstance(dofs, Sequence):
        raise ValueError(f"dofs = {dofs!r} must be {allowed}")
    dofs = tuple(dofs)
    if "heave" not in dofs or any(d not in BODY_DOFS for d in dofs) or list(dofs) != sorted(
            set(dofs), key=BODY_DOFS.index):
        raise ValueError(f"dofs = {dofs!r} must be {allowed}")
    return dofs


def _entries(name: str, value: Any) -> list[Any]:
    """The per-corner entries of ``value``: a list/tuple, the last axis of an array, a CasADi vector."""
    if isinstance(value, (list, tuple)):
        entries = list(value)
    elif bk.is_symbolic(value):
        entries = [value[i] for i in range(value.numel())]
    elif isinstance(value, np.ndarray) and value.ndim >= 1:
        entries = [value[..., i] for i in range(value.shape[-1])]
    else:
        raise ValueError(f"{name} = {value!r} must have one entry per corner (a list, a tuple, an array "
                         "whose last axis runs over the corners, or a CasADi vector)")
    if not entries:
        raise ValueError(f"{name} is empty: a body needs at least one corner")
    return entries


class _Body(NamedTuple):
    dofs: tuple[str, ...]
    k: int
    p: dict[str, Any]           # checked scalars and per-corner lists
    bars: list[tuple[int, int, Any]]
    seat: list[Any]


def _parse(dofs: Any, bars: Any = (), seat: Any = (0.0, 0.0, 0.0), restrain: bool = False,
           **args: Any) -> _Body:
    """Check and normalise the arguments a function takes (``args``: the names of :data:`_DOMAINS`)."""
    dofs = _check_dofs(dofs)
    for dof, name in _INERTIAS.items():
        if name not in args:
            continue
        if dof in dofs and args[name] is None:
            raise ValueError(f"{name} is required: {dof!r} is in dofs {dofs}")
        if dof not in dofs:
            if args[name] is not None:
                raise ValueError(f"{name} is given but {dof!r} is not in dofs {dofs}: add {dof!r} or "
                                 f"drop {name}")
            del args[name]
    k, reference = 0, ""
    for name in _PER_CORNER:
        if name not in args:
            continue
        args[name] = _entries(name, args[name])
        if not k:
            k, reference = len(args[name]), name
        elif len(args[name]) != k:
            raise ValueError(f"{name} has {len(args[name])} entries but {reference} has {k}: give one "
                             "per corner")
    if not isinstance(bars, (list, tuple)):
        raise ValueError(f"bars = {bars!r} must be a sequence of (i, j, k_c) triples")
    for n, bar in enumerate(bars):
        if not (isinstance(bar, (list, tuple)) and len(bar) == 3):
            raise ValueError(f"bars[{n}] = {bar!r} must be (i, j, k_c): two corner indices and a "
                             "coupling rate")
        i, j = bar[:2]
        if not all(isinstance(c, (int, np.integer)) and not isinstance(c, bool) and 0 <= c < k
                   for c in (i, j)) or i == j:
            raise ValueError(f"bars[{n}] joins corners ({i!r}, {j!r}): two different corner indices "
                             f"0..{k - 1} are allowed")
    if not (isinstance(seat, (list, tuple)) and len(seat) == 3):
        raise ValueError(f"seat = {seat!r} must be (x_s, y_s, h): ahead of, left of and above the CoG (m)")
    groups: dict[str, dict[str, Any]] = {"positive": {}, "non_negative": {}, "finite": {}}
    for name, value in args.items():
        if name in _PER_CORNER:
            groups[_DOMAINS[name]].update({f"{name}[{i}]": v for i, v in enumerate(value)})
        else:
            groups[_DOMAINS[name]][name] = value
    groups["non_negative"].update({f"bars[{n}] rate": bar[2] for n, bar in enumerate(bars)})
    groups["finite"].update({f"seat[{i}]": v for i, v in enumerate(seat)})
    check_parameters(groups["positive"], groups["non_negative"], groups["finite"])
    p = {name: [_numeric(v) for v in value] if name in _PER_CORNER else _numeric(value)
         for name, value in args.items()}
    body = _Body(dofs, k, p, [(int(i), int(j), _numeric(rate)) for i, j, rate in bars],
                 [_numeric(v) for v in seat])
    if restrain:
        _check_restrained(body)
    return body


def _check_restrained(body: _Body) -> None:
    """``ValueError`` if the corners cannot hold every body DOF (``K`` would be singular)."""
    dofs, x, y = body.dofs, body.p["x"], body.p["y"]
    if len(dofs) == 1 or bk.is_symbolic(*x, *y):
        return
    columns = {"heave": [np.ones(np.shape(v)) for v in x], "pitch": [-np.asarray(v) for v in x],
               "roll": [np.asarray(v) for v in y]}
    rows = [np.stack(np.broadcast_arrays(*(columns[d][i] for d in dofs)), axis=-1) for i in range(body.k)]
    J = np.stack(np.broadcast_arrays(*rows), axis=-2)  # (..., k, n_body)
    if np.all(np.linalg.matrix_rank(J) == len(dofs)):
        return
    need = {("heave", "pitch"): "x: pitch needs corners at two different x positions at least",
            ("heave", "roll"): "y: roll needs corners at two different y positions at least",
            BODY_DOFS: "x, y: pitch and roll need three corners that are not on one line"}
    raise ValueError(need[dofs] + " (the body would be unrestrained)")


def _labels(corners: Any, k: int) -> tuple[str, ...]:
    if corners is None:
        return tuple(str(i) for i in range(k))
    labels = tuple(corners) if isinstance(corners, (list, tuple)) else ()
    if len(labels) != k or len(set(labels)) != k or not all(isinstance(c, str) for c in labels):
        raise ValueError(f"corners = {corners!r} must be {k} different names, one per corner")
    return labels


def names(dofs: Sequence[str], corners: int | Sequence[str]) -> Names:
    """Names of the coordinates, states, inputs and outputs of a body with ``dofs`` and ``corners``
    (a count, giving the labels ``"0", "1", …``, or the labels themselves).

    Examples
    --------
    >>> names(("heave", "pitch"), ("front", "rear")).outputs[:5]
    ('heave_accel', 'pitch_accel', 'seat_accel_z', 'seat_accel_x', 'seat_accel_y')
    """
    dofs = _check_dofs(dofs)
    if isinstance(corners, (int, np.integer)) and not isinstance(corners, bool):
        if corners < 1:
            raise ValueError(f"corners = {corners!r}: a body needs at least one corner")
        labels = _labels(None, int(corners))
    else:
        labels = _labels(corners, len(corners) if isinstance(corners, (list, tuple)) else -1)

    def each(prefix: str) -> tuple[str, ...]:
        return tuple(f"{prefix}_{c}" for c in labels)

    inputs = each("road_velocity")
    return Names(coordinates=dofs + each("wheel"),
                 states=each("tyre_deflection") + each("travel") + tuple(_RATES[d] for d in dofs)
                 + each("wheel_velocity"),
                 inputs=inputs, actuated_inputs=inputs + each("force"),
                 outputs=tuple(f"{d}_accel" for d in dofs) + ("seat_accel_z", "seat_accel_x", "seat_accel_y")
                 + each("travel") + each("tyre_load") + each("damper_velocity") + each("ride_height"))


def coupling_rate(roll_stiffness: Any, track: Any) -> Any:
    """Vertical coupling rate ``k_c = k_φ / w²`` (N/m) of an anti-roll bar of torsional stiffness
    ``k_φ`` (N m/rad of body roll relative to the wheels) between two wheels ``w`` apart (m): the bar
    energy ``½ k_φ ((s_i - s_j)/w)²`` is ``½ k_c (s_i - s_j)²``."""
    return roll_stiffness / (track * track)


# ------------------------------------------------- list algebra (NumPy and CasADi alike)
def _zero(v: Any) -> bool:
    """A literal zero: skipped, so CasADi expressions stay small and batches equal loops bit for bit."""
    return isinstance(v, float) and v == 0.0


def _dot(pairs: Any) -> Any:
    terms = [a * b for a, b in pairs if not (_zero(a) or _zero(b))]
    return sum(terms[1:], terms[0]) if terms else 0.0


def _add(u: Any, v: Any) -> Any:
    return u if _zero(v) else (v if _zero(u) else u + v)


def _neg(v: Any) -> Any:
    return 0.0 if _zero(v) else -v


def _div(v: Any, m: Any) -> Any:
    return 0.0 if _zero(v) else v / m


def _t(A: list[list[Any]]) -> list[list[Any]]:
    return [list(col) for col in zip(*A)]


def _mm(A: list[list[Any]], B: list[list[Any]]) -> list[list[Any]]:
    cols = _t(B)
    return [[_dot(zip(row, col)) for col in cols] for row in A]


def _diag(d: Sequence[Any]) -> list[list[Any]]:
    return [[v if i == j else 0.0 for j in range(len(d))] for i, v in enumerate(d)]


def _congruence(G: list[list[Any]], W: list[list[Any]]) -> list[list[Any]]:
    """``Gᵀ W G`` for a symmetric ``W``: the upper triangle once, mirrored (exactly symmetric)."""
    WG = _mm(W, G)
    n = len(G[0])
    upper = {(i, j): _dot((G[e][i], WG[e][j]) for e in range(len(G))) for i in range(n) for j in range(i, n)}
    return [[upper[min(i, j), max(i, j)] for j in range(n)] for i in range(n)]


def _combine(pairs: Sequence[tuple[Any, list[Any]]]) -> list[Any]:
    """``Σ w_k row_k`` of equal-length rows."""
    return [_dot((w, row[j]) for w, row in pairs) for j in range(len(pairs[0][1]))]


# ------------------------------------------------------------------ the equations
def _geometry(body: _Body) -> list[list[Any]]:
    """``G`` (k x n): the travels ``s_i = z - x_i θ + y_i φ - w_i`` per unit of the coordinates."""
    rows = []
    for i in range(body.k):
        point = {"heave": 1.0, "pitch": _neg(body.p["x"][i]), "roll": body.p["y"][i]}
        rows.append([point[d] for d in body.dofs] + [-1.0 if j == i else 0.0 for j in range(body.k)])
    return rows


def _travel_stiffness(body: _Body) -> list[list[Any]]:
    """``K_s`` (k x k): the springs ``diag(k_s)`` plus each bar ``k_c`` on ``s_i - s_j``."""
    K = _diag(body.p["ks"])
    for i, j, rate in body.bars:
        for a, b in ((i, i), (j, j)):
            K[a][b] = _add(K[a][b], rate)
        for a, b in ((i, j), (j, i)):
            K[a][b] = _add(K[a][b], _neg(rate))
    return K


def _masses(body: _Body) -> list[Any]:
    return [body.p["ms"]] + [body.p[_INERTIAS[d]] for d in body.dofs[1:]] + body.p["mu"]


def _stiffness(body: _Body) -> list[list[Any]]:
    K = _congruence(_geometry(body), _travel_stiffness(body))
    nb = len(body.dofs)
    for i, kt in enumerate(body.p["kt"]):
        K[nb + i][nb + i] = _add(K[nb + i][nb + i], kt)
    return K


def _road_input(dofs: tuple[str, ...], kt: list[Any]) -> list[list[Any]]:
    return [[0.0] * len(kt) for _ in dofs] + _diag(kt)


# ------------------------------------------------------------------ matrices
def mass_matrix(dofs: Sequence[str], *, ms: Any, mu: Any, iy: Any = None, ix: Any = None) -> Any:
    """``M = diag(m_s, [I_y], [I_x], m_u,1 .. m_u,k)`` (kg, kg m²) in the coordinates of :func:`names`.

    ``iy`` (pitch) and ``ix`` (roll) are the body inertias about the CoG, given exactly when the DOF is
    in ``dofs``.
    """
    return bk.matrix(_diag(_masses(_parse(dofs, ms=ms, mu=mu, iy=iy, ix=ix))))


def damping_matrix(dofs: Sequence[str], *, x: Any, y: Any, cs: Any) -> Any:
    """``C = Gᵀ diag(c_s) G`` (N s/m): the Hessian of ``D = ½ Σ c_s ṡ²``; symmetric exactly."""
    body = _parse(dofs, x=x, y=y, cs=cs)
    return bk.matrix(_congruence(_geometry(body), _diag(body.p["cs"])))


def stiffness_matrix(dofs: Sequence[str], *, x: Any, y: Any, ks: Any, kt: Any, bars: Any = ()) -> Any:
    """``K = Gᵀ K_s G + Sᵀ diag(k_t) S`` (N/m): the Hessian of ``V`` at rest; symmetric exactly and
    positive definite (the corners must restrain every body DOF, else ``ValueError``)."""
    return bk.matrix(_stiffness(_parse(dofs, x=x, y=y, ks=ks, kt=kt, bars=bars, restrain=True)))


def road_input_matrix(dofs: Sequence[str], *, kt: Any) -> Any:
    """``K_r = Sᵀ diag(k_t)`` (n x k, N/m): the generalised forces ``K_r r`` of road elevations ``r``."""
    body = _parse(dofs, kt=kt)
    return bk.matrix(_road_input(body.dofs, body.p["kt"]))


def actuator_input_matrix(dofs: Sequence[str], *, x: Any, y: Any) -> Any:
    """``K_u = Gᵀ`` (n x k): the generalised forces of corner forces ``F`` (up on the body, down on the
    wheel): the virtual work ``F_i δs_i``."""
    return bk.matrix(_t(_geometry(_parse(dofs, x=x, y=y))))


def modes(dofs: Sequence[str], *, ms: Any, x: Any, y: Any, ks: Any, mu: Any, kt: Any, iy: Any = None,
          ix: Any = None, bars: Any = ()) -> tuple[np.ndarray, np.ndarray]:
    """Undamped natural frequencies and mode shapes, ``(K - ω² M) φ = 0`` (NumPy only).

    Returns
    -------
    (omega, shapes)
        ``omega`` (..., n): rad/s, ascending. ``shapes`` (..., n, n): column ``i`` is the mode of
        ``omega[..., i]`` in the coordinates of :func:`names`, mass normalised (``Φᵀ M Φ = I``), its
        largest mass-weighted component positive.
    """
    body = _parse(dofs, ms=ms, x=x, y=y, ks=ks, mu=mu, kt=kt, iy=iy, ix=ix, bars=bars, restrain=True)
    M, K = bk.matrix(_diag(_masses(body))), bk.matrix(_stiffness(body))
    if bk.is_symbolic(M, K):
        raise ValueError("modes: parameters must be numbers or NumPy arrays (CasADi has no symbolic "
                         "eigendecomposition)")
    scale = 1.0 / np.sqrt(np.diagonal(M, axis1=-2, axis2=-1))
    lam, V = np.linalg.eigh(scale[..., :, None] * K * scale[..., None, :])
    pick = np.argmax(np.abs(V), axis=-2)[..., None, :]
    V = V * np.sign(np.take_along_axis(V, pick, axis=-2))
    return np.sqrt(np.maximum(lam, 0.0)), scale[..., :, None] * V


# ------------------------------------------------------------------ state space
def _realisation(body: _Body, corners: Any, outputs: Any,
                 actuated: bool) -> tuple[list[list[Any]], list[list[Any]], list[list[Any]], list[list[Any]]]:
    """``(A, B, C, D)`` as nested lists of scalars (see :func:`actuated_state_space`)."""
    dofs, k, p = body.dofs, body.k, body.p
    nb = len(dofs)
    n, ns = nb + k, 2 * k + nb + k
    G = _geometry(body)
    m = _masses(body)
    on_travel = _mm(_t(G), _travel_stiffness(body))      # Gᵀ K_s (n x k)
    damping = _congruence(G, _diag(p["cs"]))              # C (n x n)
    zeros_k, zeros_2k = [0.0] * k, [0.0] * (2 * k)
    accel, force = [], []                                 # q̈ on the states, on the forces
    for r in range(n):
        on_tyre = [_div(_neg(p["kt"][i]), m[r]) if r == nb + i else 0.0 for i in range(k)]
        accel.append(on_tyre + [_div(_neg(v), m[r]) for v in on_travel[r]]
                     + [_div(_neg(v), m[r]) for v in damping[r]])
        force.append([_div(G[i][r], m[r]) for i in range(k)])
    wheel = [[1.0 if j == nb + i else 0.0 for j in range(n)] for i in range(k)]
    A = [zeros_2k + wheel[i] for i in range(k)] + [zeros_2k + G[i] for i in range(k)] + accel
    B = ([[-1.0 if j == i else 0.0 for j in range(k)] + zeros_k for i in range(k)]
         + [zeros_2k for _ in range(k)] + [zeros_k + f for f in force])

    def unit(*cols: int) -> list[Any]:
        return [1.0 if j in cols else 0.0 for j in range(ns)]

    zero_row, zero_in = [0.0] * ns, zeros_2k
    body_rows = {d: (accel[r], zeros_k + force[r]) for r, d in enumerate(dofs)}
    xs, ys, h = body.seat
    seat_z = [(1.0, "heave"), (_neg(xs), "pitch"), (ys, "roll")]
    seat_x, seat_y = [(h, "pitch")], [(_neg(h), "roll")]
    rows: dict[str, tuple[list[Any], list[Any]]] = {f"{d}_accel": body_rows[d] for d in dofs}
    for name, pairs in (("seat_accel_z", seat_z), ("seat_accel_x", seat_x), ("seat_accel_y", seat_y)):
        present = [(w, body_rows[d]) for w, d in pairs if d in body_rows]
        rows[name] = ((_combine([(w, r[0]) for w, r in present]), _combine([(w, r[1]) for w, r in present]))
                      if present else (zero_row, zero_in))
    labels = _labels(corners, k)
    per_corner = {"travel": lambda i: unit(k + i),
                  "tyre_load": lambda i: [_neg(p["kt"][i]) if j == i else 0.0 for j in range(ns)],
                  "damper_velocity": lambda i: zeros_2k + G[i],
                  "ride_height": lambda i: unit(i, k + i)}
    for kind, state_row in per_corner.items():
        rows.update({f"{kind}_{c}": (state_row(i), zero_in) for i, c in enumerate(labels)})
    if outputs is not None and not isinstance(outputs, (list, tuple)):
        raise ValueError(f"outputs = {outputs!r} must be a list or tuple of output names or mappings")
    selected = []
    for n_out, spec in enumerate(rows if outputs is None else outputs):
        terms = {spec: 1.0} if isinstance(spec, str) else spec
        if not isinstance(terms, Mapping) or not terms:
            raise ValueError(f"outputs[{n_out}] = {spec!r} must be an output name or a {{name: weight}} "
                             "mapping")
        for name in terms:
            if name not in rows:
                raise ValueError(f"outputs[{n_out}]: {name!r} is not an output of this body; the outputs are "
                                 f"{tuple(rows)}")
        check_parameters({}, finite={f"outputs[{n_out}][{name!r}]": w for name, w in terms.items()})
        if isinstance(spec, str):
            selected.append(rows[spec])
        else:
            pairs = [(_numeric(w), rows[name]) for name, w in terms.items()]
            selected.append((_combine([(w, r[0]) for w, r in pairs]),
                             _combine([(w, r[1]) for w, r in pairs])))
    C = [row for row, _ in selected]
    D = [drow for _, drow in selected]
    if not actuated:
        B, D = [row[:k] for row in B], [row[:k] for row in D]
    return A, B, C, D


def actuated_state_space(dofs: Sequence[str], *, ms: Any, x: Any, y: Any, ks: Any, cs: Any, mu: Any, kt: Any,
                         iy: Any = None, ix: Any = None, bars: Any = (), seat: Any = (0.0, 0.0, 0.0),
                         corners: Any = None, outputs: Any = None) -> tuple[Any, Any, Any, Any]:
    """First-order form driven by the road velocities and one actuator force per corner.

    Parameters
    ----------
    dofs
        Body DOFs, e.g. ``("heave", "pitch")``.
    ms, iy, ix
        Sprung mass (kg); pitch and roll inertia about the CoG (kg m²), given exactly with their DOF.
    x, y, ks, cs, mu, kt
        Per corner: position ahead of and left of the CoG (m), suspension stiffness (N/m) and damping
        (N s/m), unsprung mass (kg), tyre stiffness (N/m).
    bars
        Anti-roll bars ``(i, j, k_c)``: coupling rate ``k_c`` (N/m, >= 0) on ``s_i - s_j``.
    seat
        Seat point ``(x_s, y_s, h)`` ahead of, left of and above the CoG (m).
    corners
        Corner labels for the names of :func:`names` (default ``"0", "1", …``).
    outputs
        The outputs to return, in order: names of :func:`names`, or ``{name: weight}`` mappings for the
        row ``Σ weight · row(name)``; default all of them.

    Returns
    -------
    (A, B, C, D)
        States ``(d_1..d_k, s_1..s_k, q̇)`` (m, m, m/s and rad/s), inputs ``(ṙ_1..ṙ_k, F_1..F_k)``
        (m/s; N, up on the body, down on the wheel), outputs (default): body accelerations (m/s²,
        rad/s²), seat accelerations ``a_z = z̈ - x_s θ̈ + y_s φ̈``, ``a_x = h θ̈``, ``a_y = -h φ̈`` (the
        small rotation ``(φ, θ, 0) × (x_s, y_s, h)``; zero rows for a missing DOF; no gravity
        component), travels ``s_i`` (m), tyre loads ``-k_t d_i`` (N, > 0 compression), damper
        velocities ``ṡ_i`` (m/s; power ``c_s ṡ²``) and ride heights ``d_i + s_i`` (m: the body point
        above the road). Batched as ``backend.matrix``; ``D`` is non-zero in the force columns only.

    Notes
    -----
    ``ḋ = S q̇ - ṙ``, ``ṡ = G q̇``, ``M q̈ = -Sᵀ diag(k_t) d - Gᵀ K_s s - C q̇ + Gᵀ F``. A body
    with more corners ``k`` than body DOFs cannot follow every road: a road the body points cannot
    match by a rigid motion (the *warp* of a four-wheel car) loads the springs statically, so ``A``
    has ``k - n_body`` zero eigenvalues and independent white road velocities at all corners give
    unbounded travel variances; the forces do not excite them.

    Examples
    --------
    >>> A, B, C, D = actuated_state_space(("heave",), ms=400.0, x=[0.0], y=[0.0], ks=[2e4], cs=[1.5e3],
    ...                                   mu=[50.0], kt=[2e5], outputs=["heave_accel"])
    >>> float(D[0, 1])  # 1 N on the 400 kg body: 1/400 m/s², as the quarter car
    0.0025
    """
    body = _parse(dofs, ms=ms, iy=iy, ix=ix, x=x, y=y, ks=ks, cs=cs, mu=mu, kt=kt, bars=bars, seat=seat,
                  restrain=True)
    return tuple(bk.matrix(m) for m in _realisation(body, corners, outputs, actuated=True))


def state_space(dofs: Sequence[str], *, ms: Any, x: Any, y: Any, ks: Any, cs: Any, mu: Any, kt: Any,
                iy: Any = None, ix: Any = None, bars: Any = (), seat: Any = (0.0, 0.0, 0.0),
                corners: Any = None, outputs: Any = None) -> tuple[Any, Any, Any, Any]:
    """The passive body (``F = 0``) driven by the road velocities: :func:`actuated_state_space`
    without its force columns (``D = 0``)."""
    body = _parse(dofs, ms=ms, iy=iy, ix=ix, x=x, y=y, ks=ks, cs=cs, mu=mu, kt=kt, bars=bars, seat=seat,
                  restrain=True)
    return tuple(bk.matrix(m) for m in _realisation(body, corners, outputs, actuated=False))
