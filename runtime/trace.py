"""The one trace type: what an episode (simulator or surrogate) produces and monitors read."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np


def numeric(params: Mapping[str, float | str]) -> dict[str, float]:
    """The numeric values of an episode's parameters (an `Options` name is not a number):
    what expressions over the parameters can read."""
    return {k: float(v) for k, v in params.items() if not isinstance(v, str)}


def perception_error(values: np.ndarray, nominal: np.ndarray) -> np.ndarray:
    """A perception output's error against its nominal value, y - nominal, with +inf (nothing
    detected) kept as +inf."""
    with np.errstate(invalid="ignore"):
        return np.where(values == math.inf, math.inf, values - nominal)


#: The largest finite value a trace read from a file may hold (`Trace.check`).
MAX_MAGNITUDE = 1e12


@dataclass
class PerceptionTrace:
    """One perception output over an episode: the estimates and the truth they estimate.

    `values` holds +inf where the module detected nothing (e.g. no cone in view).
    """

    truth: str | None
    values: np.ndarray
    true_values: np.ndarray


@dataclass
class Trace:
    """A closed-loop trace xi = (x(.), y(.), u(.)) sampled every `dt` seconds from t = 0.

    - signals: the spec signals and the model state alpha(x_S(i)), by name;
    - observables: the simulator observables alpha and the spec signals are computed from
      (`ego.lane_offset`, ...);
    - perception: the perception outputs y(i) with their true values;
    - controls: the controller outputs u(i) (every assignment of the law) and the value z(i)
      of each state of the controller that the law read at step i.
    Every array has one value per sample.
    """

    dt: float
    signals: dict[str, np.ndarray]
    observables: dict[str, np.ndarray] = field(default_factory=dict)
    perception: dict[str, PerceptionTrace] = field(default_factory=dict)
    controls: dict[str, np.ndarray] = field(default_factory=dict)
    params: dict[str, float | str] = field(default_factory=dict)  # a scenario's Value per name
    controller: dict[str, float] = field(default_factory=dict)

    @property
    def length(self) -> int:
        return len(next(iter(self.signals.values()))) if self.signals else 0

    @property
    def times(self) -> np.ndarray:
        return np.arange(self.length) * self.dt

    def table(self) -> dict[str, np.ndarray]:
        """Every named series a spec may read: signals, perception outputs, controls and the
        controller's state."""
        merged: dict[str, np.ndarray] = dict(self.observables)
        merged.update({name: p.values for name, p in self.perception.items()})
        merged.update(self.controls)
        merged.update(self.signals)
        return merged

    def to_json(self) -> dict:
        """A JSON-ready dict (strict JSON: no bare Infinity or NaN). A non-finite sample is
        written as the string "inf", "-inf" or "nan", so `from_json` gives back every value
        exactly."""
        return {
            "dt": self.dt,
            "params": dict(self.params),
            "controller": dict(self.controller),
            "signals": {k: _json_list(v) for k, v in self.signals.items()},
            "observables": {k: _json_list(v) for k, v in self.observables.items()},
            "perception": {
                k: {
                    "truth": p.truth,
                    "values": _json_list(p.values),
                    "true_values": _json_list(p.true_values),
                }
                for k, p in self.perception.items()
            },
            "controls": {k: _json_list(v) for k, v in self.controls.items()},
        }

    @classmethod
    def from_json(cls, record: Mapping) -> Trace:
        """Inverse of `to_json`, exact for every float. A null (what earlier versions wrote for
        any non-finite value) reads back as +inf in perception values (no detection) and NaN
        elsewhere. A record that is not a whole trace (see `check`) is a ValueError saying
        what is wrong."""
        try:
            trace = cls(
                dt=float(record["dt"]),
                params=dict(record.get("params", {})),
                controller=dict(record.get("controller", {})),
                signals={k: _array(v) for k, v in record["signals"].items()},
                observables={k: _array(v) for k, v in record.get("observables", {}).items()},
                perception={
                    k: PerceptionTrace(
                        p["truth"], _array(p["values"], math.inf), _array(p["true_values"])
                    )
                    for k, p in record.get("perception", {}).items()
                },
                controls={k: _array(v) for k, v in record.get("controls", {}).items()},
            )
        except (KeyError, TypeError, ValueError, AttributeError) as error:
            raise ValueError(f"malformed ({type(error).__name__}: {error})") from None
        trace.check()
        return trace

    def check(self) -> None:
        """Raise ValueError unless this is a whole trace: a positive finite `dt`, at least one
        signal, every series one value per sample (the same number of samples), and no finite
        value beyond MAX_MAGNITUDE (no SI quantity of a
        closed loop is that large, and the learner's arithmetic would overflow on it)."""
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, not {self.dt}")
        if not self.signals:
            raise ValueError("it has no signals")
        n = self.length
        series = {f"signal {k}": v for k, v in self.signals.items()}
        series.update({f"observable {k}": v for k, v in self.observables.items()})
        series.update({f"control {k}": v for k, v in self.controls.items()})
        for name, p in self.perception.items():
            series[f"perception {name} values"] = p.values
            series[f"perception {name} true values"] = p.true_values
        for name, values in series.items():
            if values.ndim != 1 or len(values) != n:
                raise ValueError(f"{name} has {values.size} samples, the signals {n}")
            finite = values[np.isfinite(values)]
            if finite.size and np.abs(finite).max() > MAX_MAGNITUDE:
                raise ValueError(f"{name} holds {np.abs(finite).max():g}, beyond {MAX_MAGNITUDE:g}")


#: How a non-finite sample is spelt in a trace's JSON (JSON numbers cannot be infinite or NaN).
_NON_FINITE = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}


def _json_list(values: np.ndarray) -> list[float | str]:
    return [
        float(v) if math.isfinite(v) else ("nan" if math.isnan(v) else "inf" if v > 0 else "-inf")
        for v in np.asarray(values, dtype=float)
    ]


def _array(values: list[float | str | None], missing: float = math.nan) -> np.ndarray:
    return np.array(
        [missing if v is None else _NON_FINITE[v] if isinstance(v, str) else v for v in values],
        dtype=float,
    )
