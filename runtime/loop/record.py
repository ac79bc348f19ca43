"""The record of one iteration of Algorithm 1: DIR/iter-NN/iteration.json, and one entry of
result.json's `iterations`. The loop fills it step by step (synthesis, falsification, learning);
`cegis check` prints it as a row and the report renders it."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any


@dataclass
class IterationRecord:
    """What iteration `iteration` did. Values are in the scenario's declared units.

    - controller: p as synthesized (declared units); synthesis: its synthesis.json record;
    - times: wall-clock seconds of each step run so far (synthesis_s, falsification_s,
      certificate_s, learning_s);
    - falsification: the campaign's falsification.json summary (absent when synthesis failed);
    - certificate: after a campaign that found nothing, the certificate of p (certificate.json:
      violations of n fresh i.i.d. worlds); its violations are the iteration's counterexamples;
    - counterexamples: {"new", "total"}: this iteration's (campaign's or certificate's) and
      Xi*'s so far;
    - classification: counterexamples per class (cegis.runtime.loop.classify.CLASSES);
    - held_out_coverage: per output, how many of the new counterexamples' perception samples
      lay inside the model synthesis played against ({"inside", "total"});
    - changed: whether any new counterexample left that model (class outside_model);
    - model: the learned model's path in the run folder and its clusters and miss regions per
      output.
    The steps not run are None and absent from the JSON.
    """

    iteration: int
    controller: dict[str, float]
    synthesis: dict[str, Any]
    times: dict[str, float | None] = field(default_factory=dict)
    falsification: dict[str, Any] | None = None
    certificate: dict[str, Any] | None = None
    counterexamples: dict[str, int] | None = None
    classification: dict[str, int] | None = None
    held_out_coverage: dict[str, dict[str, int]] | None = None
    changed: bool | None = None
    model: dict[str, Any] | None = None

    def to_json(self) -> dict[str, Any]:
        """The JSON object, fields in declaration order, steps not run left out."""
        record = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if value is not None:
                record[f.name] = value
        return record

    @classmethod
    def from_json(cls, record: dict[str, Any]) -> IterationRecord:
        return cls(**record)

    @property
    def synthesized(self) -> bool:
        return self.synthesis.get("status") == "success"

    def regions(self) -> int | str:
        """Clusters and miss regions of the learned model ("-" without one)."""
        if not self.model:
            return "-"
        return sum(o["clusters"] + o["miss_regions"] for o in self.model["outputs"].values())
