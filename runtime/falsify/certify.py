"""The statistical certificate of a controller on the simulator: `cegis certify`, and the last
step of a successful `cegis check`.

N worlds are drawn i.i.d. from the scenario's parameter distributions (a `random` campaign) and
the controller runs on each: k violations of N, and the exact one-sided Clopper-Pearson upper
bound on its violation probability at confidence C, a failed simulation counted as a violation
(so the bound holds whatever the failed worlds would have done). The positive control, a second
controller, runs on the same N worlds (the same campaign seed draws the same worlds): both
rates, the paired table and the exact McNemar p-value show that the campaign could have seen a
failure. In the paired table a failed simulation is a violation of the certified controller and
no violation of the control, the side of each that weakens the claim.

Each controller's campaign is a falsification run folder like any other (DIR/controller and
DIR/against: store.sqlite, samples.csv, falsification.json), so it resumes after a kill and
runs on local workers or Dask; DIR/certificate.json holds the certificate.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cegis.files import write_json
from cegis.runtime.falsify.analysis import clopper_pearson_upper, mcnemar_exact
from cegis.runtime.falsify.campaign import CampaignConfig, CampaignResult
from cegis.runtime.falsify.run import Execution, falsify
from cegis.runtime.scenario import CertifySettings, Scenario
from cegis.runtime.settings import SEED, check_fields

CERTIFICATE = "certificate.json"
CONTROLLER, AGAINST = "controller", "against"  # the campaigns' run folders in DIR
BATCH = 32  # worlds proposed at once: the sampler is not adaptive, so only idle time depends on it

_DECLARED = {f.name: f.metadata for f in dataclasses.fields(CertifySettings)}


@dataclass(frozen=True)
class CertifyConfig:
    """What defines a certificate: how many worlds, the confidence of the bound, the seed of
    the campaign that draws the worlds."""

    n: int = field(default=1000, metadata={**_DECLARED["n"], "min": 1})
    confidence: float = field(default=0.95, metadata=_DECLARED["confidence"])
    seed: int = field(default=0, metadata=SEED)

    def __post_init__(self) -> None:
        check_fields(self, lambda name: f"--{name}")

    def campaign(self) -> CampaignConfig:
        return CampaignConfig(sampler="random", budget=self.n, seed=self.seed, batch=BATCH)


def certificate_seed(seed: int, attempt: int = 0) -> int:
    """The campaign seed of a check run's certificate: the run's seed `seed`, `attempt` the
    certificates the run took before (each after a campaign that found nothing; a certificate
    that finds a violation sends the loop on, and the next one draws fresh worlds). It lies in
    [2^32, 2^33), where no campaign of the loop lies (`derived_seed` draws 32-bit values, the
    bench's independent check uses seeds near 10^6), so its worlds are a stream of their own."""
    return 2**32 + int(np.random.SeedSequence([seed, attempt, 4]).generate_state(1)[0])


def certify(
    scenario: Scenario,
    controller: Mapping[str, float],
    out: str | Path,
    config: CertifyConfig,
    against: Mapping[str, float] | None = None,
    execution: Execution | None = None,
    resume: bool = False,
) -> dict[str, Any]:
    """Certify `controller` (SI values) on `config.n` worlds, with `against` (SI) as the
    positive control if given; each campaign continues its stored samples when `resume`.
    Writes OUT/certificate.json and returns its record."""
    out = Path(out)
    campaign = config.campaign()
    runs = {}
    for label, values in ((CONTROLLER, controller), (AGAINST, against)):
        if values is not None:
            folder = out / label
            again = resume and (folder / "store.sqlite").exists()
            runs[label] = falsify(
                scenario, values, folder, campaign, execution or Execution(), again
            )
    result, summary = runs[CONTROLLER]
    record = certificate(result, summary["specs"], config, runs.get(AGAINST))
    write_json(out / CERTIFICATE, record)
    return record


def certificate(
    result: CampaignResult,
    specs: list[str],
    config: CertifyConfig,
    control: tuple[CampaignResult, dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """The certificate.json record of a certificate campaign (and its control's campaign and
    falsification.json summary)."""
    samples = result.samples
    violations = sum(s.violated for s in samples)
    errors = sum(s.status != "ok" for s in samples)
    record: dict[str, Any] = {
        "n": len(samples),
        "violations": violations,
        "errors": errors,
        "confidence": config.confidence,
        "upper_bound": clopper_pearson_upper(violations + errors, len(samples), config.confidence),
        "specs": {
            spec: sum(s.status == "ok" and spec in s.violated_specs for s in samples)
            for spec in specs
        },
        "seed": config.seed,
        "against": None,
    }
    if control is not None:
        against, summary = control
        pairs = [
            (s.violated or s.status != "ok", c.violated)
            for s, c in zip(samples, against.samples, strict=True)
        ]
        paired = {
            "both": pairs.count((True, True)),
            "controller_only": pairs.count((True, False)),
            "against_only": pairs.count((False, True)),
            "neither": pairs.count((False, False)),
        }
        record["against"] = {
            "controller": summary["controller"],
            "violations": sum(c.violated for c in against.samples),
            "paired": paired,
            "mcnemar_p": mcnemar_exact(paired["controller_only"], paired["against_only"]),
        }
    return record


def describe(record: Mapping[str, Any], units: Mapping[str, str] | None = None) -> list[str]:
    """The certificate in a few lines of text (the command's output and the check's)."""
    n, k, e = record["n"], record["violations"], record["errors"]
    confidence = f"{record['confidence'] * 100:g}%"
    lines = [
        f"certificate: {k} violations of {n} worlds, {e} failed simulations; violation "
        f"probability <= {record['upper_bound']:.3%} at {confidence} confidence "
        f"(exact Clopper-Pearson, failed simulations counted as violations)",
        "  violations per spec: "
        + ", ".join(f"{spec} {count}" for spec, count in record["specs"].items()),
    ]
    control = record["against"]
    if control is not None:
        units = units or {}
        shown = ", ".join(
            f"{name}={value:.4g}{' ' + units[name] if units.get(name) else ''}"
            for name, value in control["controller"].items()
        )
        paired = control["paired"]
        lines += [
            f"positive control ({shown}): {control['violations']} violations of {n} "
            f"({control['violations'] / n:.1%}; the controller {k / n:.1%})",
            f"  paired: both violate {paired['both']}, only the controller "
            f"{paired['controller_only']}, only the control {paired['against_only']}, neither "
            f"{paired['neither']}; exact McNemar p = {control['mcnemar_p']:.3g}",
        ]
    return lines
