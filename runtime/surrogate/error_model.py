"""The learned perception error model E of the paper's Eq. (4): what synthesis plays against.

For each perceived output y_i whose `perceive` line has an `E(...)` term,

    h_M,i(x) = {nominal_i(x)} + E_i(x),   E_i(x) = {0}                     if x lies in no D_j,
                                          E_i(x) = union of R_j(x), x in D_j  otherwise,

where a cluster j has a domain D_j over the E inputs (the paper's axis-aligned box, or a convex
polytope: a box in the cluster's principal axes, or its points' convex hull) and a band
R_j(x) = [low_j(x), up_j(x)] with linear ends (low_j(x) = a . x + b). A miss region is a
cluster whose range is {+inf}: the module may detect nothing there (a cone out of range). All
values are SI, inputs in the order of the `E(...)` call (its features).

Queries are vectorised and work on numpy arrays and torch tensors alike (`x` shaped [..., k]),
so the synthesizer can ask for every state of a batch of rollouts at once. The JSON form is
versioned and human-readable (see `to_json`); `load` refuses a foreign or corrupt file with a
one-line error.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cegis.diagnostics import CegisError
from cegis.files import write_json

FORMAT = "cegis-error-model"
VERSION = 1

#: Slack of `contains` (absolute, and relative to the value): LP solutions are exact only to the
#: solver's tolerance, so a learner must widen its bands by at least this much past its data.
TOLERANCE = 1e-9


@dataclass(frozen=True)
class Box:
    """An axis-aligned box over the E inputs (SI); a degenerate side (low == high) is allowed."""

    low: tuple[float, ...]
    high: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.low) != len(self.high):
            raise ValueError("a box needs as many low as high bounds")
        if any(not (lo <= hi) for lo, hi in zip(self.low, self.high, strict=True)):
            raise ValueError(f"a box needs low <= high, got {self.low} .. {self.high}")

    def holds(self, x: Any) -> Any:
        """Whether each point of `x` [..., k] lies in the box (closed): a bool array [...]."""
        low, high = _like(x, self.low), _like(x, self.high)
        return ((x >= low) & (x <= high)).all(-1)

    def vertices(self) -> np.ndarray:
        """The 2^k corners, shaped [2^k, k] (repeated corners kept for a degenerate side)."""
        grids = np.meshgrid(*zip(self.low, self.high, strict=True), indexing="ij")
        return np.stack([g.reshape(-1) for g in grids], axis=-1)


@dataclass(frozen=True)
class Polytope:
    """A convex polytope {x : A x <= b} over the E inputs (SI), with `corners`: points whose
    convex hull contains it (its vertices, or those of a polytope it was cut from), where a band
    is kept uncrossed and by which it is drawn."""

    A: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    corners: tuple[tuple[float, ...], ...]

    def __post_init__(self) -> None:
        k = len(self.corners[0]) if self.corners else 0
        if not self.corners or any(len(c) != k for c in self.corners):
            raise ValueError("a polytope needs corners of one dimension")
        if len(self.A) != len(self.b) or any(len(row) != k for row in self.A):
            raise ValueError(f"a polytope needs one bound per face and {k} coefficients each")

    @property
    def low(self) -> tuple[float, ...]:
        """The lower corner of the box around it."""
        return tuple(float(v) for v in np.min(self.corners, axis=0))

    @property
    def high(self) -> tuple[float, ...]:
        return tuple(float(v) for v in np.max(self.corners, axis=0))

    def holds(self, x: Any) -> Any:
        """Whether each point of `x` [..., k] lies in the polytope (closed): a bool array [...]."""
        A, b = _like(x, self.A), _like(x, self.b)
        return ((x[..., None, :] * A).sum(-1) <= b).all(-1)

    def vertices(self) -> np.ndarray:
        """The corners, shaped [m, k]."""
        return np.asarray(self.corners, dtype=float)


#: A cluster's domain D_j.
Domain = Box | Polytope


@dataclass(frozen=True)
class Linear:
    """a . x + b over the E inputs."""

    coef: tuple[float, ...]
    bias: float

    def __call__(self, x: Any) -> Any:
        return (x * _like(x, self.coef)).sum(-1) + self.bias


@dataclass(frozen=True)
class Cluster:
    """One local error model: for x in `domain`, low(x) <= e <= up(x). `points` counts the data
    it was fitted to."""

    domain: Domain
    low: Linear
    up: Linear
    points: int = 0


@dataclass(frozen=True)
class MissRegion:
    """A box of states where the module may report nothing (+inf)."""

    domain: Box
    points: int = 0


@dataclass(frozen=True)
class Bands:
    """The model at a batch of states x [...]: the J clusters' intervals and which hold x, and
    whether each of the M miss regions holds x. Where no cluster and no miss region holds x, the
    error is exactly 0 (the paper's h*_M)."""

    low: Any  # [..., J]
    up: Any  # [..., J]
    active: Any  # [..., J] bool
    miss: Any  # [..., M] bool

    @property
    def exact(self) -> Any:
        """[...] bool: no cluster and no miss region holds x (E = {0})."""
        return ~(self.active.any(-1) | self.miss.any(-1))

    @property
    def may_miss(self) -> Any:
        """[...] bool: +inf (no detection) is possible."""
        return self.miss.any(-1)


@dataclass(frozen=True)
class Intervals:
    """E(x) at a batch of states as a union of intervals: E(x) is the union of [low, up] over
    the columns where `active` holds, plus +inf where `may_miss` holds. The last column is
    [0, 0], active exactly where no cluster and no miss region holds x (E = {0})."""

    low: Any  # [..., J + 1]
    up: Any  # [..., J + 1]
    active: Any  # [..., J + 1] bool
    may_miss: Any  # [...] bool


@dataclass(frozen=True)
class OutputModel:
    """E_i for one perception output: its inputs (surrogate states), clusters and miss regions."""

    output: str
    inputs: tuple[str, ...]
    clusters: tuple[Cluster, ...] = ()
    miss_regions: tuple[MissRegion, ...] = ()

    def __post_init__(self) -> None:
        k = len(self.inputs)
        for region in (*self.clusters, *self.miss_regions):
            if len(region.domain.low) != k:
                raise ValueError(f"{self.output}: a domain must have {k} dimensions")
        for cluster in self.clusters:
            if len(cluster.low.coef) != k or len(cluster.up.coef) != k:
                raise ValueError(f"{self.output}: a band needs {k} coefficients")

    def bands(self, x: Any) -> Bands:
        """The intervals of every cluster at the states `x` [..., k] (numpy or torch)."""
        shape = tuple(x.shape[:-1])
        if self.clusters:
            low = _stack([c.low(x) for c in self.clusters], x)
            up = _stack([c.up(x) for c in self.clusters], x)
            active = _stack([c.domain.holds(x) for c in self.clusters], x)
        else:
            low = up = _zeros(x, (*shape, 0))
            active = _zeros(x, (*shape, 0)) > 0
        if self.miss_regions:
            miss = _stack([m.domain.holds(x) for m in self.miss_regions], x)
        else:
            miss = _zeros(x, (*shape, 0)) > 0
        return Bands(low, up, active, miss)

    def intervals(self, x: Any) -> Intervals:
        """E(x) at the states `x` [..., k] (numpy or torch) as one union of intervals, the
        exact case {0} included as a last [0, 0] column (see `Intervals`)."""
        b = self.bands(x)
        zero = _zeros(x, (*tuple(x.shape[:-1]), 1))
        return Intervals(
            _concat([b.low, zero], x),
            _concat([b.up, zero], x),
            _concat([b.active, b.exact[..., None]], x),
            b.may_miss,
        )

    def contains(self, x: Any, error: Any) -> Any:
        """Whether each error e (y - nominal, +inf for no detection) lies in E(x): bool [...]."""
        b = self.bands(x)
        e = error[..., None]
        slack = TOLERANCE * (1 + abs(e))
        finite = (e >= b.low - slack) & (e <= b.up + slack) & b.active
        exact = b.exact & (abs(error) <= TOLERANCE)
        missed = b.may_miss & (error == math.inf)
        return finite.any(-1) | exact | missed

    def to_json(self) -> dict[str, Any]:
        return {
            "inputs": list(self.inputs),
            "clusters": [
                {
                    "domain": _box_json(c.domain),
                    "low": {"coef": list(c.low.coef), "bias": c.low.bias},
                    "up": {"coef": list(c.up.coef), "bias": c.up.bias},
                    "points": c.points,
                }
                for c in self.clusters
            ],
            "miss_regions": [
                {"domain": _box_json(m.domain), "points": m.points} for m in self.miss_regions
            ],
        }

    @classmethod
    def from_json(cls, output: str, record: Mapping[str, Any]) -> OutputModel:
        return cls(
            output,
            tuple(str(n) for n in record["inputs"]),
            tuple(
                Cluster(
                    _box(c["domain"]),
                    _linear(c["low"]),
                    _linear(c["up"]),
                    int(c.get("points", 0)),
                )
                for c in record.get("clusters", [])
            ),
            tuple(
                MissRegion(_box(m["domain"]), int(m.get("points", 0)))
                for m in record.get("miss_regions", [])
            ),
        )


@dataclass(frozen=True)
class ErrorModel:
    """E for every perceived output with an `E(...)` term; outputs not listed are exact.

    `provenance` records where the model came from (scenario name, path and digest, the run
    folders, the seed, the learner's parameters); it is carried through JSON unchanged.
    """

    outputs: Mapping[str, OutputModel] = field(default_factory=dict)
    provenance: Mapping[str, Any] = field(default_factory=dict)

    @property
    def clusters(self) -> int:
        """Clusters and miss regions over every output."""
        return sum(len(m.clusters) + len(m.miss_regions) for m in self.outputs.values())

    def to_json(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "version": VERSION,
            **dict(self.provenance),
            "outputs": {name: m.to_json() for name, m in self.outputs.items()},
        }

    @classmethod
    def from_json(cls, record: Mapping[str, Any]) -> ErrorModel:
        outputs = {name: OutputModel.from_json(name, m) for name, m in record["outputs"].items()}
        provenance = {k: v for k, v in record.items() if k not in ("format", "version", "outputs")}
        return cls(outputs, provenance)

    def save(self, path: str | Path) -> None:
        """Write the JSON file atomically (a crash never leaves half a model)."""
        write_json(Path(path), self.to_json())


def load(path: str | Path) -> ErrorModel:
    """Read a model file; anything but a cegis error model of this version is a CegisError."""
    path = Path(path)
    if not path.is_file():
        raise CegisError(f"{path}: no such model file")
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise CegisError(f"{path}: not a cegis error model (not JSON: {error})") from None
    if not isinstance(record, dict) or record.get("format") != FORMAT:
        raise CegisError(f'{path}: not a cegis error model (no "format": "{FORMAT}")')
    if record.get("version") != VERSION:
        raise CegisError(
            f"{path}: error model version {record.get('version')!r}, this cegis reads {VERSION}"
        )
    try:
        return ErrorModel.from_json(record)
    except (KeyError, TypeError, ValueError) as error:
        raise CegisError(f"{path}: corrupt error model ({type(error).__name__}: {error})") from None


def _box_json(domain: Domain) -> dict[str, Any]:
    if isinstance(domain, Polytope):
        return {
            "A": [list(r) for r in domain.A],
            "b": list(domain.b),
            "corners": [list(c) for c in domain.corners],
        }
    return {"low": list(domain.low), "high": list(domain.high)}


def _box(record: Mapping[str, Any]) -> Domain:
    if "A" in record:
        return Polytope(
            tuple(_finite(r) for r in record["A"]),
            _finite(record["b"]),
            tuple(_finite(c) for c in record["corners"]),
        )
    return Box(_finite(record["low"]), _finite(record["high"]))


def _linear(record: Mapping[str, Any]) -> Linear:
    (bias,) = _finite([record["bias"]])
    return Linear(_finite(record["coef"]), bias)


def _finite(values: Sequence[Any]) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"non-finite number in {list(values)}")
    return out


def _is_torch(x: Any) -> bool:
    return type(x).__module__.startswith("torch")


def _like(x: Any, values: Sequence[float]) -> Any:
    """`values` as an array of x's kind (numpy or torch, same dtype and device)."""
    if _is_torch(x):
        import torch

        return torch.as_tensor(values, dtype=x.dtype, device=x.device)
    return np.asarray(values, dtype=float)


def _stack(parts: list[Any], x: Any) -> Any:
    if _is_torch(x):
        import torch

        return torch.stack(parts, dim=-1)
    return np.stack(parts, axis=-1)


def _concat(parts: list[Any], x: Any) -> Any:
    if _is_torch(x):
        import torch

        return torch.cat(parts, dim=-1)
    return np.concatenate(parts, axis=-1)


def _zeros(x: Any, shape: tuple[int, ...]) -> Any:
    if _is_torch(x):
        import torch

        return torch.zeros(shape, dtype=x.dtype, device=x.device)
    return np.zeros(shape)
