"""The learned perception model in words (`cegis model show`, the check report): per output its
clusters (domain box, band ends as formulas, points) and miss regions, in the states' units."""

from __future__ import annotations

from cegis.runtime.surrogate.error_model import Domain, ErrorModel, Polytope


def _number(value: float) -> str:
    return f"{value:.4g}"


def _formula(coef: tuple[float, ...], bias: float, inputs: tuple[str, ...]) -> str:
    """a . x + b as text: `0.013 + 0.05 d - 1.2 theta` (zero terms left out; a feature that is
    not a name in parentheses: `0.05 (d + 6 * sin(theta))`)."""
    text = _number(bias)
    for c, name in zip(coef, inputs, strict=True):
        if c != 0:
            term = name if name.isidentifier() else f"({name})"
            text += f" {'-' if c < 0 else '+'} {_number(abs(c))} {term}"
    return text


def _box_text(low: tuple[float, ...], high: tuple[float, ...], inputs, units) -> str:
    parts = []
    for lo, hi, name in zip(low, high, inputs, strict=True):
        unit = f" {units[name]}" if units.get(name) else ""
        parts.append(f"{name} in [{_number(lo)}, {_number(hi)}]{unit}")
    return ", ".join(parts)


def _domain_text(domain: Domain, inputs, units) -> str:
    """A box as its sides; a polytope as its faces within the box around it."""
    box = _box_text(domain.low, domain.high, inputs, units)
    if isinstance(domain, Polytope):
        return f"a polytope of {len(domain.b)} faces within {box}"
    return box


def _scores_text(scores: dict, learner: dict, unit: str) -> str:
    """`learn choose score`'s table in one line: clusters: score (held-out coverage)."""
    parts = []
    for k, row in scores.items():
        share = f"{row['inside'] / row['total']:.0%}" if row["total"] else "-"
        parts.append(f"{k}: {_number(row['score'])} ({share})")
    score = f"interval score [{unit}]" if unit else "interval score"
    return (
        f"  {score} at coverage {learner.get('coverage')}, {learner.get('folds')}-fold over "
        "traces, by number of clusters (held-out coverage): " + ", ".join(parts)
    )


def describe(model: ErrorModel) -> str:
    """The model in words: per output its clusters (domain, band, points) and miss regions."""
    p = model.provenance
    units = dict(p.get("units", {}))
    learner = p.get("learner", {})
    scenario = p.get("scenario", {})
    data = p.get("data", {})
    lines = [
        f"error model of {scenario.get('name', '?')} ({scenario.get('path', '?')}), "
        f"{data.get('traces', '?')} traces from {len(p.get('runs', []))} run(s); "
        f"{learner.get('method', '?')}, domain {learner.get('domain', 'box')}, seed "
        f"{p.get('seed', '?')}, region {learner.get('region', '?')}, margin "
        f"{learner.get('margin', '?')}"
    ]
    fits = p.get("fit", {})
    for name, output in model.outputs.items():
        unit = units.get(name, "")
        fit = fits.get(name, {})
        chosen = ""
        if fit:
            bound = learner.get("bound")
            worst = fit.get("worst_mean_width", 0.0)
            if learner.get("clusters"):
                chosen = f"; {learner['clusters']} clusters asked for"
            elif fit.get("scores"):
                chosen = (
                    f"; {fit.get('clusters')} clusters by the least held-out interval score "
                    f"(worst cluster mean width {_number(worst)} {unit}, bound {bound} {unit})"
                )
            else:
                verdict = "met" if fit.get("bound_met") else "NOT met"
                chosen = (
                    f"; bound {bound} {unit} {verdict} (worst cluster mean width "
                    f"{_number(worst)} {unit} with {fit.get('clusters')} clusters)"
                )
        points = data.get("points", {}).get(name, "?")
        lines.append(
            f"{name} = nominal + E({', '.join(output.inputs)}): {len(output.clusters)} clusters, "
            f"{len(output.miss_regions)} miss regions, {points} points{chosen}"
        )
        for j, c in enumerate(output.clusters, 1):
            lines.append(
                f"  cluster {j} ({c.points} points): {_domain_text(c.domain, output.inputs, units)}"
            )
            lines.append(
                f"    error from {_formula(c.low.coef, c.low.bias, output.inputs)} "
                f"to {_formula(c.up.coef, c.up.bias, output.inputs)} {unit}".rstrip()
            )
        for j, m in enumerate(output.miss_regions, 1):
            lines.append(
                f"  miss region {j} ({m.points} points): "
                f"{_box_text(m.domain.low, m.domain.high, output.inputs, units)}: "
                "no detection (inf) possible"
            )
        lines.append("  elsewhere: error 0 (the nominal model)")
        if fit.get("scores"):
            lines.append(_scores_text(fit["scores"], learner, unit))
        held = p.get("held_out", {}).get(name)
        if held:
            share = held["inside"] / held["total"] if held["total"] else float("nan")
            lines.append(
                f"  held-out coverage: {held['inside']} of {held['total']} samples ({share:.0%}) "
                f"inside the model learned without their trace ({held['folds']}-fold over traces)"
            )
            if "widening" in held:
                lines.append(_widening_text(held, unit))
    return "\n".join(lines)


def _widening_text(held: dict, unit: str) -> str:
    """`learn calibrate conformal`'s widening in one line."""
    level = f"{held['coverage']:.0%}"
    widening = held["widening"]
    if widening is None:
        return (
            f"  bands not widened: too few traces for a {level} conformal quantile over traces "
            "(calibrate conformal)"
        )
    if widening == 0:
        return (
            f"  bands not widened: at least {level} of the held-out errors lie inside "
            "(calibrate conformal)"
        )
    amount = f"{_number(widening)} {unit}".rstrip()
    return (
        f"  bands widened by {amount} on both sides: the {level} conformal quantile of the "
        "held-out errors' distances to E(x) (calibrate conformal)"
    )
