"""DIR/report.html: one self-contained page (images embedded, no external reference) that tells
what a check run did, rendered from the run folder alone (`cegis report DIR` renders it again)."""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path
from typing import Any

from cegis.diagnostics import CegisError
from cegis.runtime.falsify.store import Store
from cegis.runtime.inputs import changed_inputs
from cegis.runtime.learning.describe import describe
from cegis.runtime.loop.classify import CLASSES
from cegis.runtime.loop.record import IterationRecord
from cegis.runtime.loop.rundir import CONFIG, RESULT, RunDir, read_json, read_result
from cegis.runtime.report.plots import plot_progress, plot_traces
from cegis.runtime.scenario import Scenario
from cegis.runtime.surrogate.error_model import load
from cegis.runtime.synthesis.result import worst_case_lines
from cegis.runtime.trace import Trace

REPORT = "report.html"
PLOTS = "plots"
WORST_TRACES = 3  # counterexamples drawn per controller

_CLASS_WORDS = {
    "outside_model": "(a) perception left h_M",
    "spec_not_modelled": "(d) violates only specs phi_M does not have",
    "synthesis_missed": "(b) replay on the surrogate violates phi_M",
    "dynamics_mismatch": "(c) replay satisfies phi_M: dynamics or alpha mismatch",
}

_STYLE = """
body { font-family: sans-serif; max-width: 62em; margin: 2em auto; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }
td, th { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; }
th { background: #f3f3f3; } .success { color: #11772d; } .failure { color: #b3261e; }
.inconclusive { color: #a86400; } img { max-width: 100%; } code { font-size: 0.95em; }
.note { color: #555; font-size: 0.9em; }
pre { font-size: 0.8em; background: #f7f7f7; padding: 0.5em; overflow-x: auto; }
"""


def write_report(root: str | Path, scenario: Scenario) -> Path:
    """Render DIR/report.html (and its PNGs in DIR/plots) from the run folder and the scenario
    it ran (the caller loads it: the one the run recorded, or the user's --scenario)."""
    run = RunDir(root)
    result = read_result(run.root)
    try:
        page = _render(run, result, scenario)
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as error:
        raise CegisError(
            f"{run.root / RESULT}: a cegis check result of the wrong shape "
            f"({type(error).__name__}: {error})"
        ) from None
    path = run.root / REPORT
    path.write_text(page, encoding="utf-8")
    return path


def _render(run: RunDir, result: dict[str, Any], scenario: Scenario) -> str:
    plots = run.root / PLOTS
    plots.mkdir(exist_ok=True)
    iterations = [IterationRecord.from_json(it) for it in result["iterations"]]
    images: list[tuple[str, Path]] = [
        ("Falsification per iteration", plot_progress(iterations, plots / "progress.png"))
    ]
    ran = [it for it in iterations if it.falsification]
    if ran:
        first, last = ran[0], ran[-1]
        for label, it in (("first", first), ("last", last)):
            traces = _worst_traces(run, it.iteration)
            if traces:
                title = f"Worst traces of the {label} controller ({_controller(it)})"
                images.append((title, plot_traces(scenario, traces, title, plots / f"{label}.png")))
            if first is last:
                break
    proof = read_json(run.root / "proof.json")
    if proof is not None and (run.root / "proof.png").is_file():
        share = (
            f", {100 * proof['unproved_share']:.3g}% unproved" if proof["unproved_share"] else ""
        )
        title = f"Proof on the surrogate (cegis prove): {proof['status'].replace('_', ' ')}{share}"
        images.append((title, run.root / "proof.png"))
    model_images = _model_images(run, scenario, iterations, plots)
    return _page(run, result, iterations, images, model_images, scenario.step)


def scenario_notes(root: Path, scenario: Scenario) -> list[str]:
    """A note when `scenario` is not the file the run was made with, or the files it reads
    changed since."""
    result = read_result(root)
    config = read_json(root / CONFIG)
    inputs = config.get("inputs") if isinstance(config, dict) else None
    changed = changed_inputs(scenario, inputs, result["scenario_sha256"])
    if not changed:
        return []
    return [
        f"note: the run {root} was made with other inputs than {scenario.source} "
        f"(differing: {', '.join(changed)}); its traces are drawn with this scenario"
    ]


def _worst_traces(run: RunDir, k: int) -> list[Trace]:
    """Up to WORST_TRACES counterexamples of iteration k, lowest robustness first, or the
    stored worst trace of a campaign that found none."""
    path = run.worst_trace(k)
    worst = read_json(path)
    if worst is not None:
        try:
            return [Trace.from_json(worst)]
        except ValueError as error:
            raise CegisError(f"{path}: {error}") from None
    store_path = run.store(k)
    if not store_path.is_file():
        return []
    with Store(store_path) as store:
        found = sorted(
            (s for s in store.samples() if s.violated), key=lambda s: min(s.robustness.values())
        )
        return [t for s in found[:WORST_TRACES] if (t := store.trace(s.index)) is not None]


def _model_images(
    run: RunDir, scenario: Scenario, iterations: list[IterationRecord], plots: Path
) -> list[tuple[int, list[Path]]]:
    from cegis.runtime.learning.plots import plot_model

    out = []
    pool: list[Trace] = []  # Xi*: the counterexamples up to each iteration
    for it in iterations:
        store_path = run.store(it.iteration)
        if store_path.is_file():
            with Store(store_path) as store:
                pool += store.counterexamples()
        if not it.model:
            continue
        model = load(run.root / it.model["path"])
        folder = plots / f"model-{it.iteration:02d}"
        folder.mkdir(exist_ok=True)
        out.append((it.iteration, plot_model(model, scenario, folder, list(pool))))
    return out


def _controller(it: IterationRecord) -> str:
    return ", ".join(f"{k} = {v:.4g}" for k, v in it.controller.items())


def _embed(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(path.stem)}" src="data:image/png;base64,{data}">'


def _number(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}" if math.isfinite(value) else str(value)
    return html.escape(str(value))


def _page(
    run: RunDir,
    result: dict[str, Any],
    iterations: list[IterationRecord],
    images: list[tuple[str, Path]],
    model_images: list[tuple[int, list[Path]]],
    step: float,
) -> str:
    e = html.escape
    units = result["controller_units"]
    final = ", ".join(
        f"{k} = {v:.4g}{' ' + units[k] if units.get(k) else ''}"
        for k, v in result["controller"].items()
    )
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>cegis check: {e(result['name'])}</title><style>{_STYLE}</style></head><body>",
        f"<h1>cegis check: {e(result['name'])}</h1>",
        f'<p class="{e(result["status"])}"><b>{e(result["status"])}</b> '
        f"({e(result['reason'])}) after {len(iterations)} iterations, "
        f"{result['simulations']} simulations, {result['counterexamples']} counterexamples.</p>",
        f"<p>{'Final' if result['status'] == 'success' else 'Last'} controller: "
        f"<code>{e(final)}</code></p>",
        f'<p class="note">Scenario <code>{e(result["scenario"])}</code> (sha256 '
        f"{e(result['scenario_sha256'][:16])}...), seed {result['seed']}, at most "
        f"{result['max_iterations']} iterations.</p>",
        *_certificate(result.get("certificate"), units),
        "<h2>Iterations</h2>",
        _iteration_table(iterations),
        _class_legend(),
    ]
    for title, path in images:
        parts += [f"<h2>{e(title)}</h2>", _embed(path)]
    for k, paths in model_images:
        parts.append(f"<h2>Learned perception model after iteration {k}</h2>")
        parts += [_embed(p) for p in paths]
    parts.append("<h2>Details and insights</h2>")
    for it in iterations:
        parts.append(_details(it, run, step))
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def _certificate(record: dict[str, Any] | None, units: dict[str, str]) -> list[str]:
    """The certificate of a success: both controllers' violations of the same n i.i.d. worlds,
    the bound, the paired table and McNemar's exact test."""
    if record is None:
        return []
    n, k, e = record["n"], record["violations"], record["errors"]
    control = record["against"]
    specs = ", ".join(f"{html.escape(s)} {c}" for s, c in record["specs"].items())
    parts = [
        "<h2>Certificate</h2>",
        f"<p>The final controller violates a spec in <b>{k} of {n}</b> worlds drawn i.i.d. "
        f"from the parameter distributions ({e} simulations failed). With "
        f"{record['confidence'] * 100:g}% confidence its violation probability is at most "
        f"<b>{record['upper_bound']:.3%}</b> (exact one-sided Clopper-Pearson bound; failed "
        f"simulations counted as violations). Violations per spec: {specs}.</p>",
    ]
    if control is None:
        parts.append(
            '<p class="note">No positive control: the loop\'s first controller is its final '
            "one.</p>"
        )
    else:
        shown = ", ".join(
            f"{name} = {value:.4g}{' ' + units[name] if units.get(name) else ''}"
            for name, value in control["controller"].items()
        )
        m, paired = control["violations"], control["paired"]
        parts += [
            f"<p>Positive control, the first controller (<code>{html.escape(shown)}</code>), on "
            f"the same worlds: <b>{m} of {n}</b> violate ({m / n:.1%}; the final controller "
            f"{k / n:.1%}); "
            f"exact McNemar p = {control['mcnemar_p']:.3g}.</p>",
            "<table><tr><th></th><th>control violates</th><th>control holds</th></tr>"
            f"<tr><th>final violates</th><td>{paired['both']}</td>"
            f"<td>{paired['controller_only']}</td></tr>"
            f"<tr><th>final holds</th><td>{paired['against_only']}</td>"
            f"<td>{paired['neither']}</td></tr></table>",
            '<p class="note">In the paired table a failed simulation counts as a violation of '
            "the final controller and as none of the control.</p>",
        ]
    parts.append(
        f'<p class="note">Worlds drawn by a <code>random</code> campaign with seed '
        f"{record['seed']}, a stream no other step of the loop uses "
        f"(<code>iter-NN/certificate/</code> of the last iteration).</p>"
    )
    return parts


def _iteration_table(iterations: list[IterationRecord]) -> str:
    head = (
        "<tr><th>iteration</th><th>controller</th><th>synthesis</th><th>worst-case "
        "robustness on M</th><th>simulations</th><th>counterexamples (new / total)</th>"
        "<th>certificate (violations / worlds)</th><th>clusters</th><th>a / b / c / d</th>"
        "<th>model changed</th></tr>"
    )
    rows = [head]
    for it in iterations:
        synthesis = it.synthesis
        falsified = it.falsification or {}
        found = it.counterexamples
        certified = it.certificate
        clusters = it.regions()
        classes = it.classification
        cells = [
            str(it.iteration),
            f"<code>{html.escape(_controller(it))}</code>",
            html.escape(str(synthesis.get("status"))),
            _number(_overall(synthesis)),
            _number(falsified.get("simulations")),
            f"{found['new']} / {found['total']}" if found else "-",
            f"{certified['violations']} / {certified['n']}" if certified else "-",
            str(clusters),
            " / ".join(str(classes[c]) for c in CLASSES) if classes else "-",
            _number(it.changed),
        ]
        rows.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    return "<table>" + "".join(rows) + "</table>"


def _overall(synthesis: dict[str, Any]) -> Any:
    robustness = synthesis.get("robustness")
    if isinstance(robustness, dict):
        return robustness.get("overall")
    return robustness


def _class_legend() -> str:
    items = "".join(f"<li>{html.escape(_CLASS_WORDS[c])}</li>" for c in CLASSES)
    legend = '<p class="note">Counterexample classes, in the order applied:</p>'
    return f'{legend}<ul class="note">{items}</ul>'


def _details(it: IterationRecord, run: RunDir, step: float) -> str:
    e = html.escape
    lines = [f"<h3>Iteration {it.iteration}: <code>{e(_controller(it))}</code></h3><ul>"]
    synthesis = it.synthesis
    lines.append(
        f"<li>Synthesis: {e(str(synthesis.get('status')))} ({e(str(synthesis.get('reason')))}); "
        f"worst-case robustness on the surrogate {_number(_overall(synthesis))}.</li>"
    )
    if synthesis.get("status") != "success" and synthesis.get("worst_case"):
        worst = "\n".join(worst_case_lines(synthesis["worst_case"], step))
        lines.append(
            "<li>Why no controller is feasible: the best one's worst case on the model "
            f"(the clusters and band positions the adversary played):<pre>{e(worst)}</pre></li>"
        )
    falsified = it.falsification
    if falsified:
        rate = falsified["violation_rate"]
        lines.append(
            f"<li>Falsification ({e(falsified['sampler'])}, seed {falsified['seed']}): "
            f"{falsified['simulations']} simulations, {falsified['counterexamples']} "
            f"counterexamples, {falsified['errors']} errors, lowest robustness "
            f"{_number(falsified['min_robustness'])}; violation rate {_number(rate['rate'])}.</li>"
        )
        for rule in falsified["rules"]:
            lines.append(f"<li>Counterexamples when <code>{e(rule)}</code></li>")
    certified = it.certificate
    if certified:
        learned = "; its violations are this iteration's counterexamples"
        lines.append(
            f"<li>Certificate (<code>iter-{it.iteration:02d}/certificate/</code>, seed "
            f"{certified['seed']}): {certified['violations']} of {certified['n']} fresh worlds "
            f"violate, {certified['errors']} simulations failed"
            f"{learned if certified['violations'] else ''}.</li>"
        )
    coverage = it.held_out_coverage
    if coverage:
        shown = ", ".join(
            f"{e(name)}: {c['inside']} of {c['total']} inside" for name, c in coverage.items()
        )
        lines.append(
            f"<li>The new counterexamples' perception samples against the model synthesis "
            f"played against: {shown}.</li>"
        )
    lines.append("</ul>")
    if it.model:
        relative = it.model["path"]
        lines.append(
            f'<p class="note">The perception model learned from every counterexample so far '
            f"(<code>{e(relative)}</code>):</p><pre>{e(describe(load(run.root / relative)))}</pre>"
        )
    return "\n".join(lines)
