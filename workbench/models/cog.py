"""Centre-of-gravity identification from weighbridge readings (book Sec. 3 intro, Eq. 3.3–3.6).

The book finds ``x_G`` from one level axle load (Eq. 3.3), the lateral position from
the left/right split (Eq. 3.4) and the height from one axle load with the other axle
lifted (Eq. 3.5–3.6). Here any number of readings, each with its standard deviation,
determine the unknowns ``θ = (m, x_G, y_G, z_G)`` by weighted least squares:

- every reading is *linear* in the moments ``β = (m, m x_G, m y_G, m z_G)``
  (:mod:`workbench.models.stability`): :func:`linear_wls` solves that WLS with CVXPY
  (Clarabel or OSQP) or the normal equations, and carries the covariance to ``θ`` by the
  delta method;
- the CoG coordinates are ratios of moments, so :func:`estimate_cog` solves for ``θ``
  itself by nonlinear least squares (``scipy.optimize.least_squares``, exact Jacobian) and
  reports the Gauss–Newton covariance ``(Jᵀ W J)⁻¹``, confidence ellipses, residuals and an
  identifiability verdict. The two agree (``θ`` is a reparametrisation of ``β``), which the
  tests check.

Readings are CSV rows ``kind, axis, angle_deg, value_N, sd_N`` (see ``docs/cog.md``).
"""

from __future__ import annotations

import csv
import io
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import optimize, stats

from workbench.models.stability import (
    AXES,
    KINDS,
    UNKNOWNS,
    RigidVehicle,
    VehicleGeometry,
    front_share_coefficients,
    lateral_shift_coefficient,
)
from workbench.models.vehicle import GRAVITY

COLUMNS = ("kind", "axis", "angle_deg", "value_N", "sd_N")
"""Required CSV columns, in any order; further columns are kept only to tell repeated rows apart."""
CONDITION_THRESHOLD = 100.0
"""Largest acceptable condition number of the weighted Jacobian in natural units (see ``docs/cog.md``)."""
SINGULAR = 1.0 / np.sqrt(np.finfo(float).eps)
"""Condition number beyond which the design is structurally rank deficient (≈ 6.7e7)."""
LINEAR_SOLVERS = ("clarabel", "osqp", "normal")


class UnidentifiableDesign(ValueError):
    """The readings cannot separate the unknowns (the weighted Jacobian is rank deficient)."""


class PoorlyIdentified(UserWarning):
    """The readings separate the unknowns only weakly (condition number above the threshold)."""


# ----------------------------------------------------------------------------------------- readings

@dataclass(frozen=True)
class Readings:
    """Validated weighbridge readings (arrays of one length ``n``).

    Attributes
    ----------
    kind, axis : arrays of str
        What was weighed (a key of ``stability.KINDS``) and the attitude (``stability.AXES``).
    angle : array
        Tilt angle, rad (0 for ``level``).
    value, sd : arrays
        The reading and its standard deviation, N.
    row : array of int
        Row number in the source (the header is row 1), for messages.
    source : str
        File name or a label, for messages.
    """

    kind: np.ndarray
    axis: np.ndarray
    angle: np.ndarray
    value: np.ndarray
    sd: np.ndarray
    row: np.ndarray
    source: str = "<readings>"

    def __len__(self) -> int:
        return len(self.value)

    @property
    def angle_deg(self) -> np.ndarray:
        """Tilt angle, degrees."""
        return np.degrees(self.angle)

    @classmethod
    def from_arrays(cls, kind: Sequence[str], axis: Sequence[str], angle_deg: Any, value: Any, sd: Any,
                    source: str = "<readings>", row: Any = None, extra: np.ndarray | None = None) -> Readings:
        """Validated readings from columns (row numbers default to 2, 3, ... as in a CSV file).

        Parameters
        ----------
        kind, axis, angle_deg, value, sd : sequences of length ``n``
            The CSV columns.
        source : str
            Name used in error messages.
        row : sequence of int, optional
            Row numbers for messages.
        extra : array of shape (n, k), optional
            Further columns (as codes) that distinguish otherwise identical rows.

        Returns
        -------
        Readings

        Raises
        ------
        ValueError
            Naming the source and the first bad row: unknown kind or axis, angle outside
            (-90°, 90°), a level reading with an angle, a negative or non-finite load, a
            non-positive sd, or a duplicate row.
        """
        kind, axis = np.asarray(kind, dtype=str), np.asarray(axis, dtype=str)
        n = len(kind)
        angle_deg, value, sd = (np.broadcast_to(np.asarray(v, dtype=float), (n,))
                                for v in (angle_deg, value, sd))
        row = np.arange(2, n + 2) if row is None else np.asarray(row, dtype=int)
        if n == 0:
            raise ValueError(f"{source}: no readings")
        known_kind, known_axis = np.isin(kind, list(KINDS)), np.isin(axis, AXES)
        _, codes = np.unique(np.char.add(np.char.add(kind, "\x1f"), axis), return_inverse=True)
        key = np.column_stack([codes, angle_deg, value, sd] + ([] if extra is None else [extra]))
        _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
        first_of = first[inverse.ravel()]
        checks = [
            (~known_kind, lambda i: f"kind '{kind[i]}' is unknown (allowed: {', '.join(KINDS)})"),
            (~known_axis, lambda i: f"axis '{axis[i]}' is unknown (allowed: {', '.join(AXES)})"),
            (~np.isfinite(angle_deg), lambda i: f"angle {angle_deg[i]} is not finite"),
            (np.abs(angle_deg) >= 90.0, lambda i: f"angle {angle_deg[i]:g}° is outside (-90°, 90°)"),
            ((axis == "level") & (angle_deg != 0.0),
             lambda i: f"axis level with angle {angle_deg[i]:g}° (a level reading has angle 0)"),
            (~np.isfinite(value), lambda i: f"load {value[i]} is not finite"),
            (value < 0.0, lambda i: f"load {value[i]:g} N is negative"),
            (~(sd > 0.0) | ~np.isfinite(sd), lambda i: f"sd {sd[i]:g} N must be positive and finite"),
            (first_of != np.arange(n), lambda i: f"duplicate of row {row[first_of[i]]}"),
        ]
        bad = np.zeros(n, dtype=bool)
        for mask, _ in checks:
            bad |= mask
        if bad.any():
            i = int(np.flatnonzero(bad)[np.argmin(row[bad])])
            message = next(text(i) for mask, text in checks if mask[i])
            raise ValueError(f"{source}: row {row[i]}: {message}")
        return cls(kind, axis, np.radians(angle_deg), value, sd, row, source)




def parse_readings(text: str, source: str = "<string>") -> Readings:
    """Readings from CSV text (header row with :data:`COLUMNS`; blank lines and ``#`` lines skipped).

    Parameters
    ----------
    text : str
        The CSV content.
    source : str
        Name used in error messages.

    Returns
    -------
    Readings

    Raises
    ------
    ValueError
        ``"<source>: row <r>: <what is wrong>"`` for missing columns, a wrong number of
        fields, a non-numeric entry, and everything :meth:`Readings.from_arrays` refuses.
    """
    reader = csv.reader(io.StringIO(text), skipinitialspace=True)
    header, rows, lines = None, [], []
    for fields in reader:
        if not fields or not "".join(fields).strip() or fields[0].lstrip().startswith("#"):
            continue
        fields = [f.strip() for f in fields]
        if header is None:
            header = fields
            header_line = reader.line_num
            missing = [c for c in COLUMNS if c not in header]
            if missing:
                raise ValueError(f"{source}: row {header_line}: missing column(s) {', '.join(missing)} "
                                 f"(required: {', '.join(COLUMNS)})")
            continue
        if len(fields) != len(header):
            raise ValueError(f"{source}: row {reader.line_num}: {len(fields)} fields, the header has "
                             f"{len(header)}")
        rows.append(fields)
        lines.append(reader.line_num)
    if header is None:
        raise ValueError(f"{source}: no header row (required: {', '.join(COLUMNS)})")
    table = np.array(rows, dtype=str).reshape(len(rows), len(header))
    column = {name: table[:, j] for j, name in enumerate(header)}
    numbers = {}
    for name in ("angle_deg", "value_N", "sd_N"):
        try:
            numbers[name] = column[name].astype(float)
        except ValueError:
            for entry, line in zip(column[name], lines):
                try:
                    float(entry)
                except ValueError:
                    raise ValueError(f"{source}: row {line}: {name} '{entry}' is not a number") from None
    extras = [j for j, name in enumerate(header) if name not in COLUMNS]
    extra = (np.column_stack([np.unique(table[:, j], return_inverse=True)[1] for j in extras])
             if extras else None)
    return Readings.from_arrays(column["kind"], column["axis"], numbers["angle_deg"], numbers["value_N"],
                                numbers["sd_N"], source=source, row=lines, extra=extra)


def read_readings(path: str | Path) -> Readings:
    """Readings from a CSV file; error messages name ``path`` (see :func:`parse_readings`)."""
    return parse_readings(Path(path).read_text(), source=str(path))


def write_readings(readings: Readings, path: str | Path) -> None:
    """Write readings as CSV with the columns :data:`COLUMNS` (``repr`` precision: reads back exactly)."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        w.writerows(zip(readings.kind, readings.axis, map(repr, readings.angle_deg.tolist()),
                        map(repr, readings.value.tolist()), map(repr, readings.sd.tolist())))


# ------------------------------------------------------------------------------------------- design

def _wheel_weights(kind: np.ndarray) -> np.ndarray:
    """Rows of ``stability.KINDS`` for an array of (valid) kinds, shape (n, 4)."""
    names = np.array(list(KINDS))
    order = np.argsort(names)
    index = order[np.searchsorted(names[order], kind)]
    return np.array(list(KINDS.values()))[index].reshape(-1, 4)


@dataclass(frozen=True)
class WeighingDesign:
    """Which readings are taken: kinds, attitudes and angles (degrees), one entry per reading."""

    kind: tuple[str, ...]
    axis: tuple[str, ...]
    angle_deg: tuple[float, ...]

    def repeat(self, n: int) -> WeighingDesign:
        """Every reading taken ``n`` times."""
        return WeighingDesign(self.kind * n, self.axis * n, self.angle_deg * n)

    @classmethod
    def standard(cls, pitch_deg: float = 25.0, roll_deg: float = 15.0) -> WeighingDesign:
        """Four level wheel loads; both axles with the front lifted by ``pitch_deg`` and with the
        rear lifted; left and right with the left side lifted by ``roll_deg`` (10 readings)."""
        wheels = ("front_left", "front_right", "rear_left", "rear_right")
        kind = wheels + ("front_axle", "rear_axle") * 2 + ("left", "right")
        axis = ("level",) * 4 + ("pitch_front_up",) * 2 + ("pitch_rear_up",) * 2 + ("roll_left_up",) * 2
        angle = (0.0,) * 4 + (pitch_deg,) * 4 + (roll_deg,) * 2
        return cls(kind, axis, angle)


def synthesise_readings(truth: RigidVehicle, design: WeighingDesign, sd: Any, rng: np.random.Generator,
                        source: str = "<synthetic>") -> Readings:
    """Readings of ``design`` on the vehicle ``truth`` with Gaussian noise of standard deviation ``sd``.

    Parameters
    ----------
    truth : RigidVehicle
        The known vehicle (its ballast, if any, is weighed with it).
    design : WeighingDesign
    sd : float or array of length ``n``
        Measurement standard deviation, N (stated in the readings as well).
    rng : numpy.random.Generator

    Returns
    -------
    Readings
    """
    axis, angle = np.asarray(design.axis), np.radians(np.asarray(design.angle_deg, dtype=float))
    loads = truth.loads(axis, angle)
    wheels = np.stack([loads.front_left, loads.front_right, loads.rear_left, loads.rear_right], axis=-1)
    weights = _wheel_weights(np.asarray(design.kind))
    exact = np.sum(weights * wheels, axis=-1)
    sd = np.broadcast_to(np.asarray(sd, dtype=float), exact.shape)
    value = exact + sd * rng.standard_normal(exact.shape)
    return Readings.from_arrays(design.kind, design.axis, design.angle_deg, value, sd, source=source)


# -------------------------------------------------------------------------------------------- model

class _Model:
    """Readings as functions of ``θ = (m, x_G, y_G, z_G)``: ``v = m g [p_r + s (p_f - p_r) + q y']``.

    ``s = a0 + ax x_G + az z_G`` is the front axle's share, ``y' = y_G + cz z_G`` the lateral
    position of the CoG's vertical on the ground plane (``stability.loads``); ``p_f``, ``p_r``
    are half the number of front and rear wheels the reading sums and
    ``q = ρ (c_FL - c_FR)/T_f + (1 - ρ)(c_RL - c_RR)/T_r``. ``a`` is the matrix ``A`` of
    ``v = A β``, ``β = (m, m x_G, m y_G, m z_G)``.
    """

    def __init__(self, readings: Readings, geometry: VehicleGeometry) -> None:
        c = _wheel_weights(readings.kind)
        self.pf, self.pr = (c[:, 0] + c[:, 1]) / 2, (c[:, 2] + c[:, 3]) / 2
        rho = geometry.roll_share_front
        self.q = rho * (c[:, 0] - c[:, 1]) / geometry.track_front \
            + (1 - rho) * (c[:, 2] - c[:, 3]) / geometry.track_rear
        a0, ax, az = front_share_coefficients(geometry, readings.axis, readings.angle)
        self.cz = lateral_shift_coefficient(readings.axis, readings.angle)
        dp = self.pf - self.pr
        self.a = GRAVITY * np.column_stack([self.pr + a0 * dp, ax * dp, self.q, az * dp + self.q * self.cz])
        self.value, self.sd = readings.value, readings.sd
        self.scale = np.array([1.0, geometry.wheelbase, (geometry.track_front + geometry.track_rear) / 2,
                               geometry.wheelbase])

    def natural(self, theta: np.ndarray) -> np.ndarray:
        """Natural units of the unknowns: ``(|m|, L, T, L)``."""
        return np.concatenate([[abs(theta[0])], self.scale[1:]])

    def predict(self, theta: np.ndarray) -> np.ndarray:
        m, x, y, z = theta
        return self.a @ np.array([m, m * x, m * y, m * z])

    def jacobian(self, theta: np.ndarray) -> np.ndarray:
        """``∂v/∂θ = A ∂β/∂θ``."""
        m, x, y, z = theta
        d_beta = np.array([[1.0, 0, 0, 0], [x, m, 0, 0], [y, 0, m, 0], [z, 0, 0, m]])
        return self.a @ d_beta

    def initial_guess(self) -> np.ndarray:
        """The min-norm linear WLS in ``β`` mapped to ``θ``; if its mass is not positive, a CoG midway
        between the axles with the mass that fits the readings' sum."""
        a = self.a / self.sd[:, None] * np.concatenate([[1.0], self.scale[1:]])
        beta = np.linalg.lstsq(a, self.value / self.sd, rcond=None)[0]
        if not beta[0] > 0:
            centred = np.array([1.0, self.scale[1] / 2, 0.0, 0.0])
            m0 = float(np.sum(self.value) / np.sum(self.a @ centred))
            return centred * np.array([m0 if m0 > 0 else 1.0, 1.0, 1.0, 1.0])
        return np.concatenate([[beta[0]], beta[1:] / beta[0] * self.scale[1:]])


def design_matrix(readings: Readings, geometry: VehicleGeometry) -> np.ndarray:
    """``A`` of ``v = A β``, ``β = (m, m x_G, m y_G, m z_G)``: every reading is linear in the moments.

    Returns
    -------
    numpy.ndarray
        Shape ``(n_readings, 4)``, N per (kg, kg m, kg m, kg m).
    """
    return _Model(readings, geometry).a


# -------------------------------------------------------------------------------- linear WLS (convex)

@dataclass(frozen=True)
class LinearFit:
    """Linear WLS in the moments ``β = (m, m x_G, m y_G, m z_G)`` and its delta-method transform.

    Attributes
    ----------
    beta, beta_cov : arrays (4,), (4, 4)
        Estimate and covariance ``(Aᵀ W A)⁻¹``.
    theta, theta_cov : arrays (4,), (4, 4)
        ``(m, x_G, y_G, z_G) = (β₀, β₁/β₀, β₂/β₀, β₃/β₀)`` and ``G cov_β Gᵀ`` with ``G = ∂θ/∂β``.
    solver : str
    """

    beta: np.ndarray
    beta_cov: np.ndarray
    theta: np.ndarray
    theta_cov: np.ndarray
    solver: str


def _normal_covariance(jw: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """``diag(scale) (Jᵀ J)⁻¹ diag(scale)`` of a weighted Jacobian ``jw`` whose columns are in units of
    ``scale``: the Gauss–Newton covariance, made exactly symmetric (an LU inverse is symmetric only to
    round-off, which differs between BLAS kernels)."""
    inv = np.linalg.inv(jw.T @ jw)
    return 0.5 * (inv + inv.T) * np.outer(scale, scale)


def linear_wls(readings: Readings, geometry: VehicleGeometry, solver: str = "clarabel") -> LinearFit:
    """Weighted least squares for the moments ``β = (m, m x_G, m y_G, m z_G)``.

    Minimises ``Σ ((v_i - A_i β)/σ_i)²`` — with CVXPY (``"clarabel"``, ``"osqp"``) or by
    the normal equations (``"normal"``, solved by an orthogonal factorisation). Unknowns
    are scaled by ``(m₀, m₀ L, m₀ T, m₀ L)`` first so the problem is well conditioned.

    Parameters
    ----------
    readings : Readings
    geometry : VehicleGeometry
    solver : {"clarabel", "osqp", "normal"}

    Returns
    -------
    LinearFit

    Raises
    ------
    ValueError
        If the solver is unknown.
    UnidentifiableDesign
        If ``A`` is rank deficient.
    """
    if solver not in LINEAR_SOLVERS:
        raise ValueError(f"linear_wls: solver '{solver}' unknown (allowed: {', '.join(LINEAR_SOLVERS)})")
    model = _Model(readings, geometry)
    m0 = model.initial_guess()[0]
    scale = m0 * model.scale
    a = model.a / readings.sd[:, None] * scale
    b = readings.value / readings.sd
    if np.linalg.matrix_rank(a) < 4:
        raise UnidentifiableDesign(f"{readings.source}: the readings cannot determine all four "
                                   f"moments (rank {np.linalg.matrix_rank(a)} < 4)")
    if solver == "normal":
        q, r = np.linalg.qr(a)
        u = np.linalg.solve(r, q.T @ b)
    else:
        import cvxpy as cp  # imported here: loading CVXPY costs a second at start-up

        var = cp.Variable(4)
        problem = cp.Problem(cp.Minimize(cp.sum_squares(a @ var - b)))
        options = {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100000, "polishing": True} \
            if solver == "osqp" else {}
        problem.solve(solver=solver.upper(), **options)
        if problem.status != cp.OPTIMAL:
            raise RuntimeError(f"linear_wls: {solver} returned status {problem.status}")
        u = np.asarray(var.value)
    beta = u * scale
    beta_cov = _normal_covariance(a, scale)
    m = beta[0]
    g = np.zeros((4, 4))
    g[0, 0] = 1.0
    g[1:, 0] = -beta[1:] / m ** 2
    g[1:, 1:] = np.eye(3) / m
    theta = np.concatenate([[m], beta[1:] / m])
    return LinearFit(beta, beta_cov, theta, g @ beta_cov @ g.T, solver)


# ------------------------------------------------------------------------------------ identifiability

@dataclass(frozen=True)
class Identifiability:
    """How well the readings separate the unknowns.

    Attributes
    ----------
    condition_number : float
        ``σ_max/σ_min`` of the weighted Jacobian ``W^½ J D`` with unknowns in natural units
        ``D = diag(m, L, T, L)`` (relative mass, positions as fractions of wheelbase and track);
        ``inf`` with fewer readings than unknowns.
    threshold : float
    weakest : dict
        The worst-determined combination of unknowns (components of the last right singular vector);
        the message names every unknown with a part ≥ 0.3 in the subspace of singular values below
        ``σ_max / threshold``.
    ok : bool
        ``condition_number <= threshold``.
    message : str
        One line: the verdict, the number, and what the design lacks.
    """

    condition_number: float
    threshold: float
    weakest: dict[str, float]
    ok: bool
    message: str


def _identifiability(model: _Model, readings: Readings, theta: np.ndarray,
                     threshold: float) -> Identifiability:
    natural = model.natural(theta)
    jw = model.jacobian(theta) / readings.sd[:, None] * natural
    jw = np.vstack([jw, np.zeros((max(0, 4 - len(jw)), 4))])    # fewer readings than unknowns: null rows
    _, sv, vt = np.linalg.svd(jw, full_matrices=False)
    kappa = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    weak = vt[-1] * np.sign(vt[-1][np.argmax(np.abs(vt[-1]))])
    weakest = dict(zip(UNKNOWNS, weak.tolist()))
    ok = kappa <= threshold
    if ok:
        message = (f"{readings.source}: all unknowns identifiable "
                   f"(condition number {kappa:.3g} <= {threshold:g})")
        return Identifiability(kappa, threshold, weakest, ok, message)
    # unknowns with a sizeable part in the weak subspace (singular values below σ_max / threshold)
    share = np.linalg.norm(vt[sv * threshold < sv[0]], axis=0)
    names = [UNKNOWNS[j] for j in np.argsort(-share) if share[j] >= 0.3]
    tilted = readings.axis != "level"
    lateral = model.q != 0
    hints = []
    if len(readings) < 4:
        hints.append(f"{len(readings)} readings for 4 unknowns")
    if "z_G" in names:
        largest = np.degrees(np.abs(readings.angle)).max()
        hints.append("no reading is tilted (an axle lifted or a side lifted gives the height)"
                     if not tilted.any() else f"the largest tilt angle, {largest:.3g}°, is too small to "
                                              "separate z_G")
    if "y_G" in names and not lateral.any():
        hints.append("no left/right or single-wheel reading (they give the lateral position)")
    if "x_G" in names and not (model.pf != model.pr).any():
        hints.append("no axle or single-wheel reading (they give the fore-and-aft position)")
    combo = " + ".join(f"{w:.2f}·{n}" for n, w in weakest.items() if n in names)
    verdict = "not identifiable" if kappa > SINGULAR else "poorly identified"
    message = (f"{readings.source}: {', '.join(names)} {verdict} from these readings: condition "
               f"number of the weighted Jacobian {kappa:.3g} > {threshold:.3g} (weakest combination {combo})"
               + (f"; {'; '.join(hints)}" if hints else ""))
    return Identifiability(kappa, threshold, weakest, ok, message)


# ----------------------------------------------------------------------------------------- estimate

@dataclass(frozen=True)
class Ellipse:
    """A 2-D confidence ellipse ``{p : (p - c)ᵀ C⁻¹ (p - c) <= χ²₂(level)}`` for plotting.

    Attributes
    ----------
    names : tuple of str
        The two unknowns (horizontal, vertical axis of a plot).
    centre : array (2,)
    semi_axes : array (2,)
        Major and minor semi-axis lengths.
    angle : float
        Angle of the major axis from the first unknown's axis, rad.
    level : float
    cov : array (2, 2)
    """

    names: tuple[str, str]
    centre: np.ndarray
    semi_axes: np.ndarray
    angle: float
    level: float
    cov: np.ndarray

    def contains(self, point: Any) -> Any:
        """Whether ``point`` (shape (..., 2)) lies inside."""
        d = np.asarray(point, dtype=float) - self.centre
        return np.einsum("...i,ij,...j->...", d, np.linalg.inv(self.cov), d) <= stats.chi2.ppf(self.level, 2)

    def boundary(self, n: int = 100) -> np.ndarray:
        """``n`` points on the ellipse, shape (n, 2)."""
        t = np.linspace(0.0, 2 * np.pi, n)
        c, s = np.cos(self.angle), np.sin(self.angle)
        local = np.column_stack([self.semi_axes[0] * np.cos(t), self.semi_axes[1] * np.sin(t)])
        return self.centre + local @ np.array([[c, s], [-s, c]])


@dataclass(frozen=True)
class CogEstimate:
    """Result of :func:`estimate_cog`.

    Attributes
    ----------
    values : array (4,)
        ``(m, x_G, y_G, z_G)``: kg, m, m, m.
    cov : array (4, 4)
        Gauss–Newton covariance ``(Jᵀ W J)⁻¹`` at the estimate, ``W = diag(1/σ²)`` from the stated sds.
    fitted, residuals, normalised : arrays (n,)
        Model loads at the estimate, ``value - fitted`` (N) and ``residuals / sd``.
    chi2, dof, p_value : float, int, float
        ``Σ normalised²``, ``n - 4`` and the χ² upper-tail probability (a small value says the
        stated sds are too small or the model does not fit).
    identifiability : Identifiability
    linear : LinearFit or None
        The linear WLS in the moments (None if it was skipped).
    level : float
        Default confidence level for :meth:`ellipse` and :meth:`covers`.
    """

    values: np.ndarray
    cov: np.ndarray
    fitted: np.ndarray
    residuals: np.ndarray
    normalised: np.ndarray
    chi2: float
    dof: int
    p_value: float
    identifiability: Identifiability
    linear: LinearFit | None
    level: float

    @property
    def std_errors(self) -> np.ndarray:
        """Standard errors of ``(m, x_G, y_G, z_G)``."""
        return np.sqrt(np.diag(self.cov))

    @property
    def correlation(self) -> np.ndarray:
        """Correlation matrix ``D⁻¹ C D⁻¹`` of ``(m, x_G, y_G, z_G)``, ``D = diag(standard errors)``."""
        corr = self.cov / np.outer(self.std_errors, self.std_errors)
        np.fill_diagonal(corr, 1.0)  # exactly, not to round-off
        return corr

    def intervals(self, level: float | None = None) -> np.ndarray:
        """Per-unknown confidence intervals ``θ̂ ± z se``, shape (4, 2), with ``z`` the normal quantile of
        ``(1 + level)/2``: the covariance is from the stated σ, not estimated from the residuals, so
        the normal quantile applies, not Student's t."""
        level = self.level if level is None else level
        half = stats.norm.ppf((1 + level) / 2) * self.std_errors
        return np.column_stack([self.values - half, self.values + half])

    def named(self) -> dict[str, float]:
        """``{"mass": ..., "x_G": ..., "y_G": ..., "z_G": ...}``."""
        return dict(zip(UNKNOWNS, self.values.tolist()))

    def ellipse(self, names: tuple[str, str] = ("x_G", "z_G"), level: float | None = None) -> Ellipse:
        """Confidence ellipse of two unknowns: ``("x_G", "z_G")`` side view, ``("x_G", "y_G")`` plan view."""
        level = self.level if level is None else level
        idx = [UNKNOWNS.index(n) for n in names]
        cov = self.cov[np.ix_(idx, idx)]
        eigval, eigvec = np.linalg.eigh(cov)
        semi = np.sqrt(stats.chi2.ppf(level, 2) * eigval[::-1])
        major = eigvec[:, 1]
        angle = float(np.arctan2(major[1], major[0]))
        return Ellipse(tuple(names), self.values[idx], semi, angle, level, cov)

    def covers(self, theta: Any, level: float | None = None) -> Any:
        """Whether ``theta`` (shape (..., 4)) is in the joint ``level`` confidence ellipsoid (χ², 4 dof)."""
        level = self.level if level is None else level
        d = np.asarray(theta, dtype=float) - self.values
        return np.einsum("...i,ij,...j->...", d, np.linalg.inv(self.cov), d) <= stats.chi2.ppf(level, 4)


def estimate_cog(readings: Readings, geometry: VehicleGeometry, level: float = 0.95,
                 linear_solver: str | None = "clarabel",
                 threshold: float = CONDITION_THRESHOLD) -> CogEstimate:
    """Mass and CoG from weighbridge readings by weighted nonlinear least squares.

    Minimises ``Σ ((v_i - v_i(θ))/σ_i)²`` over ``θ = (m, x_G, y_G, z_G)`` with
    ``scipy.optimize.least_squares`` and the exact Jacobian, started from the linear WLS in
    the moments (:func:`linear_wls`, or the min-norm least squares if that is skipped). The
    covariance is the Gauss–Newton ``(Jᵀ W J)⁻¹`` with the stated sds (not rescaled by
    χ²/dof; ``p_value`` tests them).

    Parameters
    ----------
    readings : Readings
    geometry : VehicleGeometry
    level : float
        Confidence level of the ellipses and ellipsoid.
    linear_solver : {"clarabel", "osqp", "normal"} or None
        Solver of the linear stage; None skips it.
    threshold : float
        Condition-number threshold of the identifiability check.

    Returns
    -------
    CogEstimate

    Raises
    ------
    ValueError
        If ``level`` is not in (0, 1).
    UnidentifiableDesign
        If the design is rank deficient (e.g. no tilted reading: z_G; fewer than 4 readings).

    Warns
    -----
    PoorlyIdentified
        If the condition number exceeds ``threshold`` (e.g. a tilt angle of a degree or two).
    """
    if not 0.0 < level < 1.0:
        raise ValueError(f"estimate_cog: level = {level} must be in (0, 1)")
    model = _Model(readings, geometry)
    theta0 = model.initial_guess()
    check = _identifiability(model, readings, theta0, SINGULAR)
    if not check.ok:
        raise UnidentifiableDesign(check.message)
    linear = None
    if linear_solver is not None:
        linear = linear_wls(readings, geometry, linear_solver)
        theta0 = linear.theta
    sd = readings.sd
    natural = model.natural(theta0)
    solution = optimize.least_squares(lambda t: (model.predict(t) - readings.value) / sd, theta0,
                                      jac=lambda t: model.jacobian(t) / sd[:, None], x_scale=natural,
                                      method="lm", xtol=1e-14, ftol=1e-14, gtol=1e-14)
    theta = solution.x
    jw = model.jacobian(theta) / sd[:, None] * natural
    cov = _normal_covariance(jw, natural)
    identifiability = _identifiability(model, readings, theta, threshold)
    if not identifiability.ok:
        warnings.warn(identifiability.message, PoorlyIdentified, stacklevel=2)
    fitted = model.predict(theta)
    residuals = readings.value - fitted
    normalised = residuals / sd
    chi2, dof = float(normalised @ normalised), len(readings) - 4
    p_value = float(stats.chi2.sf(chi2, dof)) if dof > 0 else float("nan")
    return CogEstimate(theta, cov, fitted, residuals, normalised, chi2, dof, p_value, identifiability, linear,
                       level)
