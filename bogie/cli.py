"""The ``bogie`` command line: ``bogie simulate``, ``sweep``, ``analyze``, ``continue``,
``calibrate``."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

from bogie.dynamics.branching import SWITCHES
from bogie.dynamics.classify import ClassifyOptions
from bogie.errors import BogieError, InputError, ParameterError
from bogie.model import presets
from bogie.model.params import BogieParams
from bogie.model.system import state
from bogie.studies.analyze import analyze
from bogie.studies.simulate import SimulationResult, simulate
from bogie.studies.stationary import hopf_point
from bogie.studies.sweep import SweepResult, speed_grid, sweep

DEFAULT_INITIAL_STATE = "yw1=0.012"


def load_params(preset: str, params_file: str | None) -> BogieParams:
    """The preset, with the fields of a JSON parameter file (if any) replacing its values."""
    base = presets.get(preset)
    if params_file is None:
        return base
    path = Path(params_file)
    try:
        overrides = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"cannot read parameter file {path}: {exc.strerror}") from exc
    except json.JSONDecodeError as exc:
        raise InputError(f"parameter file {path} is not valid JSON: {exc}") from exc
    if not isinstance(overrides, dict):
        raise ParameterError(f"parameter file {path} must hold a JSON object of named parameters")
    return base.replace(**overrides)


def parse_state(text: str) -> dict[str, float]:
    """``"yw1=0.012,yt=0.001"`` -> ``{"yw1": 0.012, "yt": 0.001}``."""
    components: dict[str, float] = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        name, sep, value = item.partition("=")
        if not sep:
            raise InputError(f"initial state item {item!r} must look like name=value")
        try:
            components[name.strip()] = float(value)
        except ValueError as exc:
            raise InputError(f"initial state value {value!r} of {name!r} is not a number") from exc
    return components


def _simulate_command(args: argparse.Namespace) -> int:
    params = load_params(args.preset, args.params)
    y0 = state(**parse_state(args.init))
    started = time.perf_counter()
    result = simulate(
        params,
        args.speed,
        y0,
        args.t_end,
        method=args.method,
        rtol=args.rtol,
        atol=args.atol,
        sample_rate=args.sample_rate if args.sample_rate > 0 else None,
        locate_switches=not args.no_switch_location,
        max_steps=args.max_steps,
    )
    wall = time.perf_counter() - started
    if args.json or args.out:
        text = json.dumps(result.to_dict())
        if args.out:
            Path(args.out).write_text(text + "\n", encoding="utf-8")
        else:
            print(text)
    if not args.json:
        print(_summary(result, wall))
    return 0 if result.success else 1


def _summary(result: SimulationResult, wall: float) -> str:
    sigma1 = int((result.crossings.section == 1).sum())
    sigma2 = int((result.crossings.section == 2).sum())
    stats = result.stats
    rate = result.t_final / wall if wall > 0 else float("inf")
    final = ", ".join(
        f"{name}={value:.6g}"
        for name, value in zip(
            ("yw1", "yw2", "psw1", "psw2", "yt", "pst", "pht"), result.y_final[:7], strict=True
        )
    )
    return "\n".join(
        [
            f"status: {result.status} ({result.message})",
            f"speed {result.speed:g} m/s, {result.method}, "
            f"rtol={result.rtol:g}, atol={result.atol:g}",
            f"final state at t = {result.t_final:g} s: {final}",
            f"crossings: {sigma1} on Sigma1, {sigma2} on Sigma2",
            f"steps {stats.steps}, rejected {stats.rejected_steps}, rhs evaluations "
            f"{stats.rhs_evaluations}, switching points {stats.switches_located}",
            f"wall time {wall:.3f} s ({rate:.0f} simulated s per s)" + _compile_note(),
        ]
    )


def parse_classify(text: str) -> ClassifyOptions:
    """``"cluster_tol=1e-3,max_period=8"`` -> validated :class:`ClassifyOptions`."""
    known = {f.name for f in fields(ClassifyOptions)}
    values: dict[str, float] = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or name not in known:
            raise InputError(
                f"--classify item {item!r} must be name=value with name one of {sorted(known)}"
            )
        try:
            values[name] = float(value)
        except ValueError as exc:
            raise InputError(f"--classify {name}: {value!r} is not a number") from exc
    return ClassifyOptions.from_values(values)


class Progress:
    """Speeds done, rate and ETA on stderr: one updating line on a terminal, else a line per
    tenth of the work."""

    def __init__(self, total: int, enabled: bool = True) -> None:
        self.total = total
        self.done = 0
        self.started = time.perf_counter()
        self.enabled = enabled
        self.live = sys.stderr.isatty()
        self._next_report = 0.1

    def update(self, speed: float, label: str) -> None:
        self.done += 1
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.started
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else 0.0
        line = (
            f"sweep: {self.done}/{self.total} speeds ({100 * self.done / self.total:.0f}%), "
            f"{rate:.1f} speeds/s, ETA {int(eta) // 60}:{int(eta) % 60:02d}"
            f"  [{speed:.2f} m/s: {label}]"
        )
        if self.live:
            print(f"\r{line:<110}", end="", file=sys.stderr, flush=True)
            if self.done == self.total:
                print(file=sys.stderr)
        elif self.done / self.total >= self._next_report or self.done == self.total:
            print(line, file=sys.stderr, flush=True)
            self._next_report += 0.1

    def note(self, speed: float, label: str) -> None:
        """Work beyond the counted speeds (a refinement point): one line each."""
        if self.enabled:
            print(f"{'' if not self.live else chr(13)}refine: {speed:.6f} m/s: {label:<60}",
                  end="" if self.live else "\n", file=sys.stderr, flush=True)  # fmt: skip


def _sweep_command(args: argparse.Namespace) -> int:
    params = load_params(args.preset, args.params)
    disturbance = state(**parse_state(args.init))
    keep = tuple(filter(None, (name.strip() for name in args.keep.split(","))))
    speeds = speed_grid(args.v_from, args.v_to, args.step)
    directions = 2 if args.direction == "both" else 1
    progress = Progress(directions * speeds.size, enabled=not args.quiet)
    settings = {
        "v_start": args.v_from, "v_end": args.v_to, "dv": args.step,
        "direction": args.direction, "transient": args.transient, "record": args.record,
        "disturbance": disturbance.tolist(), "warm_start": not args.cold, "keep": list(keep),
        "workers": args.workers, "warmup": args.warmup, "method": args.method,
        "rtol": args.rtol, "atol": args.atol, "refine": args.refine,
    }  # fmt: skip
    result = SweepResult(params, components=keep, settings=settings)
    classify = parse_classify(args.classify)
    settings["classify"] = asdict(classify)
    records = sweep(
        params, args.v_from, args.v_to, args.step, direction=args.direction,
        transient=args.transient, record=args.record, disturbance=disturbance,
        warm_start=not args.cold, keep=keep, workers=args.workers, warmup=args.warmup,
        method=args.method, rtol=args.rtol, atol=args.atol, classify=classify,
        refine=args.refine,
    )  # fmt: skip
    for record in records:
        result.add(record)
        if record.refined:
            progress.note(record.value, f"refining: {record.classification.label}")
        else:
            progress.update(record.value, record.classification.label)
    if args.out:
        Path(args.out).write_text(json.dumps(result.to_dict()) + "\n", encoding="utf-8")
    if args.csv:
        Path(args.csv).write_text(result.to_csv(), encoding="utf-8")
    if args.html:
        from bogie.studies.figures import resultant_diagram, to_html

        title = f"bogie-lab sweep {args.v_from:g}-{args.v_to:g} m/s ({args.preset})"
        Path(args.html).write_text(to_html(resultant_diagram(result), title), encoding="utf-8")
    print(_sweep_summary(result))
    failed = [r for r in result.records if not r.success]
    return 1 if failed else 0


def _analyze_command(args: argparse.Namespace) -> int:
    params = load_params(args.preset, args.params)
    y0 = state(**parse_state(args.init))
    started = time.perf_counter()
    analysis = analyze(
        params, args.speed, y0, transient=args.transient, record=args.record,
        sample_rate=args.sample_rate, spectrum_component=args.component,
        spectrum_method=args.spectrum_method, lyapunov=args.lyapunov,
        lyapunov_interval=args.interval, lyapunov_check=args.check, method=args.method,
        rtol=args.rtol, atol=args.atol,
    )  # fmt: skip
    wall = time.perf_counter() - started
    if args.out:
        Path(args.out).write_text(json.dumps(analysis.to_dict()) + "\n", encoding="utf-8")
    if args.html:
        from bogie.studies.figures import analysis_figure, to_html

        title = f"bogie-lab analysis at {args.speed:g} m/s ({args.preset})"
        Path(args.html).write_text(to_html(analysis_figure(analysis), title), encoding="utf-8")
    print(_analysis_summary(analysis, wall))
    return 0 if analysis.record.success else 1


def _analysis_summary(analysis: Any, wall: float) -> str:
    record = analysis.record
    lines = [
        f"V = {analysis.speed:g} m/s: {record.classification.label} ({record.status})",
        f"crossings: {int((record.crossings.section == 1).sum())} on Sigma1, "
        f"{int((record.crossings.section == 2).sum())} on Sigma2",
    ]
    spectrum = analysis.spectrum
    if spectrum is not None:
        base = f"{spectrum.base_frequency:.4f} Hz" if spectrum.base_frequency else "none"
        lines.append(
            f"spectrum of {analysis.spectrum_component}: base frequency {base}, harmonics "
            f"{list(spectrum.harmonics)}{' (odd only)' if spectrum.odd_harmonics_only else ''}"
            f", broadband fraction {spectrum.broadband_fraction:.2e}"
            f"{' (broadband)' if spectrum.broadband else ' (lines)'}"
        )
    if analysis.lyapunov is not None:
        values = ", ".join(
            f"{v:+.4f} ± {e:.4f}"
            for v, e in zip(analysis.lyapunov.exponents, analysis.lyapunov.error, strict=True)
        )
        lines.append(f"Lyapunov exponents [1/s]: {values}")
    if analysis.lyapunov_check is not None:
        lines.append(
            f"largest exponent from two trajectories: "
            f"{analysis.lyapunov_check.exponents[0]:+.4f} 1/s"
        )
    lines.append(f"wall time {wall:.2f} s")
    return "\n".join(lines)


def _continue_command(args: argparse.Namespace) -> int:
    from bogie.studies.branches import continuation_document
    from bogie.studies.stationary import hopf_record, stationary_records

    params = load_params(args.preset, args.params)
    started = time.perf_counter()
    hopf = hopf_point(params, args.v_min, args.v_max)
    wall = time.perf_counter() - started
    first = hopf_record(params, hopf)
    print(
        f"Hopf point of the stationary solution: V = {hopf.value:.9f} m/s\n"
        f"  eigenvalue pair {hopf.eigenvalue.real:+.3e} +- {hopf.frequency:.6f}i 1/s "
        f"({hopf.frequency_hz:.6f} Hz)\n"
        f"  d Re(lambda) / dV = {hopf.crossing_speed:+.6f} 1/m: "
        f"{'stability lost' if hopf.crossing_speed > 0 else 'stability gained'} as V rises\n"
        f"  type: {first['hopf_type']} ({_hopf_test(first)})\n"
        f"  located in {wall * 1e3:.1f} ms"
    )
    branch = args.from_hopf or args.from_speed is not None
    records: list[dict[str, Any]] = [first]
    if args.locus or (branch and args.html):
        records += stationary_records(params, args.v_min, args.v_max, args.step)
    status = 0
    if branch:
        periodic, status = _trace_tree(params, hopf, args)
        records += periodic
    settings = {"v_min": args.v_min, "v_max": args.v_max, "max_points": args.max_points,
                "switch": args.switch, "locus_step": args.step, "from_speed": args.from_speed,
                "toward": args.toward}  # fmt: skip
    document = continuation_document(settings, records, params)
    if args.html:
        from bogie.studies.figures import branch_figure, root_locus_figure, to_html

        locus = root_locus_figure(document)
        page = (to_html(branch_figure(document), "bogie-lab continuation", locus) if branch
                else to_html(locus, "bogie-lab root locus"))  # fmt: skip
        Path(args.html).write_text(page, encoding="utf-8")
    if args.out:
        Path(args.out).write_text(json.dumps(document) + "\n", encoding="utf-8")
    return status


def _trace_tree(
    params: BogieParams, hopf: Any, args: argparse.Namespace
) -> tuple[list[dict[str, Any]], int]:
    """The records of the tree of branches (from the Hopf point or a simulated attractor),
    special points and branches reported as they come, and the exit status."""
    from bogie.errors import ConvergenceError
    from bogie.studies.branches import tree_records
    from bogie.studies.continuation import branch_settings, start_from_hopf, start_from_speed

    settings = branch_settings(args.v_min, args.v_max, args.max_points,
                               rtol=min(args.rtol, 1e-10), atol=min(args.atol, 1e-13))  # fmt: skip
    records: list[dict[str, Any]] = []
    started = time.perf_counter()
    try:
        if args.from_speed is not None:  # through the attractor simulated there
            start = start_from_speed(params, args.from_speed, state(**parse_state(args.init)),
                                     toward=args.toward, settings=settings)  # fmt: skip
        else:
            start = start_from_hopf(params, v_min=args.v_min, v_max=args.v_max, hopf=hopf,
                                    settings=settings)  # fmt: skip
    except ConvergenceError as exc:
        print(f"no branch could be started: {exc}")
        return records, 1
    orbits = 0
    # An explicit --switch D or PD that finds nothing to start raises InputError at the end.
    for record in tree_records(params, start, settings, switch=args.switch):
        records.append(record)
        if record["type"] == "branch":
            origin = record["origin"]
            print(f"branch {record['branch']} ({record['kind']}"
                  + (f" of branch {record['mirror_of']}" if record["mirror_of"] is not None else "")
                  + (f", from {origin['value']:.6f} m/s" if origin else "") + ")")  # fmt: skip
        elif record["type"] == "branch_end":
            print(f"branch {record['branch']}: {record['points']} points, {record['reason']}")
        else:
            orbits += 1
            if record["special"] is not None:
                print(_special_line(record))
            if not args.quiet:
                print(f"\rbranch {record['branch']}: V = {record['value']:.4f} m/s, "
                      f"{'stable' if record['stable'] else 'unstable'}, {orbits} points, "
                      f"{time.perf_counter() - started:.1f} s", end="", file=sys.stderr,
                      flush=True)  # fmt: skip
    if not args.quiet:
        print(file=sys.stderr)
    print(f"{orbits} points in {time.perf_counter() - started:.1f} s")
    ended = [r for r in records if r["type"] == "branch_end"]
    failed = any(not r["reason"].startswith(("left the parameter range", "budget", "the mirror"))
                 for r in ended[:1])  # fmt: skip
    return records, 1 if failed else 0


def _hopf_test(record: dict[str, Any]) -> str:
    if record["l1"] is not None:
        return f"first Lyapunov coefficient l1 = {record['l1']:+.4g}"
    return (f"the cycles of 0.1 mm lie at {record['cycle_slope'] * 1e-4:+.4g} m/s from it; the "
            "field is not smooth at the centre without the spin preload")  # fmt: skip


def _special_line(record: dict[str, Any]) -> str:
    special = record["special"]
    precision = f"+-{special['precision']:.1e}" + ("" if special["refined"] else ", not refined")
    return (
        f"  {special['label']} ({special['kind']}) at V = {record['value']:.9f} m/s "
        f"({precision}): period {record['period']:.6f} s, "
        f"max |yw1| {record['max_abs_yw1'] * 1e3:.4f} mm"
    )


def parse_unknown(text: str) -> dict[str, Any]:
    """``name=low:high[:scale]`` as a calibration unknown (the request's form)."""
    name, _, bounds = text.partition("=")
    parts = bounds.split(":")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        entry: dict[str, Any] = {"name": name.strip(), "low": float(parts[0]),
                                 "high": float(parts[1])}  # fmt: skip
    except ValueError:
        raise InputError(
            f"an unknown is name=low:high[:log|linear], e.g. kpy=1e6:1e7; got {text!r}"
        ) from None
    if len(parts) == 3:
        entry["scale"] = parts[2].strip()
    return entry


def parse_target(text: str) -> dict[str, Any]:
    """``quantity[@speed]=value[:weight]`` as a calibration target (the request's form)."""
    quantity, _, rest = text.partition("=")
    quantity, _, speed = quantity.strip().partition("@")
    value, _, weight = rest.partition(":")
    entry: dict[str, Any] = {"quantity": quantity}
    try:
        entry["value"] = value.strip() if quantity == "hopf_type" else float(value)
        if weight:
            entry["weight"] = float(weight)
        if speed:
            entry["speed"] = float(speed)
    except ValueError:
        raise InputError(
            "a target is quantity[@speed]=value[:weight], e.g. fold_speed=74.8, "
            f"base_frequency@125=3.896:100 or hopf_type=subcritical; got {text!r}"
        ) from None
    return entry


def _calibration_request(args: argparse.Namespace) -> Any:
    """The request from --spec, completed (or overridden) by the other options."""
    from bogie.studies.calibrate import Request

    data: dict[str, Any] = {}
    if args.spec:
        data = _read_json(args.spec, "calibration spec")
        if not isinstance(data, dict):
            raise InputError(f"calibration spec {args.spec} must hold a JSON object")
    params = dict(data.get("params", {})) if isinstance(data.get("params"), dict) else {}
    if args.preset is not None:
        params["preset"] = args.preset
    if args.params is not None:
        overrides = _read_json(args.params, "parameter file")
        if not isinstance(overrides, dict):
            raise ParameterError(f"parameter file {args.params} must hold a JSON object")
        params["overrides"] = {**params.get("overrides", {}), **overrides}
    data["params"] = params
    data["unknowns"] = [*data.get("unknowns", []), *(parse_unknown(u) for u in args.unknown)]
    data["targets"] = [*data.get("targets", []), *(parse_target(t) for t in args.target)]
    for key in ("prior", "v_min", "v_max", "max_evaluations", "tolerance"):
        if getattr(args, key) is not None:
            data[key] = getattr(args, key)
    return Request.from_dict(data)


def _read_json(name: str, what: str) -> Any:
    path = Path(name)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from exc
    except json.JSONDecodeError as exc:
        raise InputError(f"{what} {path} is not valid JSON: {exc}") from exc


def _stored_evaluations(log: Path, request: dict[str, Any]) -> list[dict[str, Any]]:
    """The evaluations stored in ``log`` by an earlier run of the same request (to resume)."""
    if not log.exists() or log.stat().st_size == 0:
        return []
    lines = log.read_text(encoding="utf-8").splitlines()
    try:
        records = [json.loads(line) for line in lines if line.strip()]
    except json.JSONDecodeError:
        records = []
    if not records or records[0] != {"type": "request", "request": request}:
        raise InputError(f"{log} holds another calibration (or is not a calibration log); "
                         "remove it or give another --log")  # fmt: skip
    return [r for r in records if r.get("type") == "evaluation"]


def _calibrate_command(args: argparse.Namespace) -> int:
    from bogie.dynamics.executors import ProcessExecutor, SerialExecutor
    from bogie.studies.calibrate import Calibration, calibration_document

    request = _calibration_request(args)
    stored: list[dict[str, Any]] = []
    log = Path(args.log) if args.log else None
    if log is not None:
        stored = _stored_evaluations(log, request.as_dict())
    if args.workers < 1:
        raise InputError(f"--workers must be >= 1; got {args.workers}")
    print(f"calibrating {len(request.unknowns)} unknowns to {len(request.targets)} targets on "
          f"{args.workers} worker{'s' if args.workers > 1 else ''}"
          + (f", resuming after {len(stored)} stored evaluations" if stored else ""))  # fmt: skip
    started = time.perf_counter()
    evaluations: list[dict[str, Any]] = []
    result: Any = None
    executor = ProcessExecutor(args.workers) if args.workers > 1 else SerialExecutor()
    with (
        contextlib.closing(executor),
        _appending(log, request.as_dict(), fresh=not stored) as write,
    ):
        for item in request.run(executor, resume=stored):
            if isinstance(item, Calibration):
                result = item
                break
            record = item.as_dict()
            evaluations.append(record)
            if not item.stored:
                write(record)
            worst = max((abs(r) for r in (item.residuals or {}).values()), default=0.0)
            state = f"failed: {item.failure}" if item.failure else f"largest residual {worst:.3g}"
            print(f"{item.index:4d} {item.purpose:11s} cost {item.cost:.6g}, {state}"
                  + (" (stored)" if item.stored else ""), flush=True)  # fmt: skip
    elapsed = time.perf_counter() - started
    print(_calibration_summary(result.as_dict(), elapsed))
    if args.out:
        document = calibration_document(request.as_dict(), [*evaluations, result.as_dict()])
        Path(args.out).write_text(json.dumps(document) + "\n", encoding="utf-8")
    return 0 if result.converged else 1


class _appending:
    """A context whose value writes one JSON record per line to ``log`` (if any), the request
    first in a fresh log."""

    def __init__(self, log: Path | None, request: dict[str, Any], *, fresh: bool) -> None:
        self.log, self.request, self.fresh = log, request, fresh

    def __enter__(self) -> Any:
        if self.log is None:
            return lambda record: None
        self.file = self.log.open("w" if self.fresh else "a", encoding="utf-8")
        if self.fresh:
            self._write({"type": "request", "request": self.request})
        return self._write

    def _write(self, record: dict[str, Any]) -> None:
        self.file.write(json.dumps(record) + "\n")
        self.file.flush()

    def __exit__(self, *exc_info: object) -> None:
        if self.log is not None:
            self.file.close()


def _calibration_summary(result: dict[str, Any], elapsed: float) -> str:
    """The result as the tables a reader wants: targets, unknowns, what is not identified."""
    verdict = "converged" if result["converged"] else "not converged"
    lines = [f"{verdict} after {result['evaluations']} evaluations, {elapsed:.1f} s: "
             f"{result['message']}; cost {result['cost']:.6g}", "",
             f"  {'target':26s} {'computed':>14s} {'target':>14s} {'rel. error':>11s}"]  # fmt: skip
    for t in result["targets"]:
        if t["quantity"] == "hopf_type":
            met = "met" if t["met"] else "NOT met"
            lines.append(f"  {t['key']:26s} {t['computed']:>14s} {t['value']:>14s} {met:>11s}")
        else:
            lines.append(f"  {t['key'] + ' [' + t['unit'] + ']':26s} {t['computed']:14.8g} "
                         f"{t['value']:14.8g} {t['relative_error']:11.2e}")  # fmt: skip
    lines += ["", f"  {'unknown':8s} {'fitted':>14s} {'start':>14s} {'bounds':>24s}"]
    for u in result["unknowns"]:
        bound = f"  ON THE {u['at_bound'].upper()} BOUND" if u["at_bound"] else ""
        lines.append(f"  {u['name']:8s} {u['fitted']:14.8g} {u['start']:14.8g} "
                     f"{'[' + format(u['low'], 'g') + ', ' + format(u['high'], 'g') + ']':>24s}"
                     f" {u['scale']}{bound}")  # fmt: skip
    values = ", ".join(f"{v:.3g}" for v in result["singular_values"])
    lines += ["", f"  singular values of the weighted sensitivities: {values}"]
    for free in result["unidentified"]:
        combination = " ".join(f"{c:+.3f} d ln {n}" for n, c in free["combination"].items())
        lines.append(f"  not identified by the targets: {combination} "
                     f"(singular value {free['singular_value']:.2g})")  # fmt: skip
    return "\n".join(lines)


def _sweep_summary(result: SweepResult) -> str:
    lines = []
    for direction in ("up", "down"):
        spans = result.ranges(direction)
        if not spans:
            continue
        lines.append(f"{direction} sweep:")
        lines += [f"  {a:8.3f} .. {b:8.3f} m/s  {label}" for a, b, label in spans]
        for t in result.transitions().get(direction, []):
            lines.append(f"  transition {t.before:.10g} -> {t.after:.10g} m/s: {t.label}")
    failed = [r for r in result.records if not r.success]
    if failed:
        lines.append(
            f"{len(failed)} speeds failed, first at {failed[0].value:g} m/s: {failed[0].message}"
        )
    return "\n".join(lines)


def _add_model_options(command: argparse.ArgumentParser) -> None:
    command.add_argument(
        "--preset", default="reference", help="parameter preset (default: reference)"
    )
    command.add_argument(
        "--params",
        metavar="FILE.json",
        help="JSON object of parameters replacing the preset's values",
    )
    command.add_argument("--method", default="DOP853", choices=["DOP853", "DOP5"])
    command.add_argument("--rtol", type=float, default=1e-8)
    command.add_argument("--atol", type=float, default=1e-12)


def _compile_note() -> str:
    """Say so when this process compiled the integrator (the first run after an install)."""
    from bogie.dynamics.rk import integrate_compiled

    compiled = sum(integrate_compiled.stats.cache_misses.values())
    return "; includes compiling the integrator, a one-time cost" if compiled else ""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bogie", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)

    sim = commands.add_parser(
        "simulate",
        help="integrate the bogie at one speed",
        description="Integrate the bogie at constant speed and locate its Sigma1/Sigma2 "
        "crossings. Exit status 0 on success, 1 on numerical failure, 2 on bad input.",
    )
    _add_model_options(sim)
    sim.add_argument("--speed", type=float, required=True, help="forward speed V [m/s]")
    sim.add_argument("--t-end", type=float, required=True, help="simulated time [s]")
    sim.add_argument(
        "--init",
        default=DEFAULT_INITIAL_STATE,
        help=f"initial state as name=value,... the rest zero "
        f"(default: {DEFAULT_INITIAL_STATE}, in m, rad, m/s, rad/s)",
    )
    sim.add_argument(
        "--sample-rate",
        type=float,
        default=100.0,
        help="samples per second in the output, 0 for none (default: 100)",
    )
    sim.add_argument("--max-steps", type=int, default=10_000_000)
    sim.add_argument(
        "--no-switch-location",
        action="store_true",
        help="do not cut steps at the flange kinks (for comparisons)",
    )
    sim.add_argument("--json", action="store_true", help="print the result as JSON only")
    sim.add_argument("--out", metavar="FILE", help="write the JSON result to FILE")
    sim.set_defaults(run=_simulate_command)

    sw = commands.add_parser(
        "sweep",
        help="sweep the speed and build the resultant bifurcation diagram",
        description="Follow the attractor over a speed range, collect its Sigma1/Sigma2 points "
        "and classify the motion at each speed. Exit status 0 on success, 1 if a speed failed "
        "numerically, 2 on bad input.",
    )
    _add_model_options(sw)
    sw.add_argument("--from", dest="v_from", type=float, required=True, help="first speed [m/s]")
    sw.add_argument("--to", dest="v_to", type=float, required=True, help="last speed [m/s]")
    sw.add_argument("--step", type=float, required=True, help="speed step [m/s]")
    sw.add_argument("--direction", default="up", choices=["up", "down", "both"])
    sw.add_argument(
        "--transient", type=float, default=3.0, help="discarded time per speed [s] (default 3)"
    )
    sw.add_argument(
        "--record", type=float, default=5.0, help="recorded time per speed [s] (default 5)"
    )
    sw.add_argument(
        "--init",
        default="yw1=0.001",
        help="initial disturbance as name=value,... (default: yw1=0.001)",
    )
    sw.add_argument(
        "--cold",
        action="store_true",
        help="start every speed from the disturbance (default: warm start)",
    )
    sw.add_argument(
        "--keep", default="yt,yw1", help="state components kept at each crossing (default: yt,yw1)"
    )
    sw.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    sw.add_argument(
        "--warmup",
        type=int,
        default=3,
        help="speeds a parallel chunk runs before its range (default 3)",
    )
    sw.add_argument(
        "--classify",
        default="",
        metavar="NAME=VALUE,...",
        help="classification thresholds (bogie.dynamics.classify.ClassifyOptions): "
        + ", ".join(f"{f.name} (default {f.default})" for f in fields(ClassifyOptions)),
    )
    sw.add_argument(
        "--refine",
        type=float,
        metavar="WIDTH",
        help="then bisect the speeds around every change of the classification until it is "
        "located to WIDTH m/s (warm-started from the side the sweep comes from)",
    )
    sw.add_argument("--out", metavar="FILE.json", help="write the sweep (bogie.sweep JSON)")
    sw.add_argument("--html", metavar="FILE.html", help="write the interactive diagram")
    sw.add_argument("--csv", metavar="FILE.csv", help="write the section points")
    sw.add_argument("--quiet", action="store_true", help="no progress on stderr")
    sw.set_defaults(run=_sweep_command)

    an = commands.add_parser(
        "analyze",
        help="phase portrait, Poincaré maps, spectrum and Lyapunov exponents at one speed",
        description="Analyse the attractor at one speed after a transient. Exit status 0 on "
        "success, 1 on numerical failure, 2 on bad input.",
    )
    _add_model_options(an)
    an.add_argument("--speed", type=float, required=True, help="forward speed V [m/s]")
    an.add_argument("--transient", type=float, default=20.0, help="discarded time [s]")
    an.add_argument("--record", type=float, default=20.0, help="analysed time [s]")
    an.add_argument(
        "--init",
        default=DEFAULT_INITIAL_STATE,
        help=f"initial state as name=value,... (default: {DEFAULT_INITIAL_STATE})",
    )
    an.add_argument("--sample-rate", type=float, default=1000.0, help="samples per s [Hz]")
    an.add_argument("--component", default="yt", help="component for the spectrum (yt)")
    an.add_argument("--spectrum-method", default="welch", choices=["welch", "periodogram"])
    an.add_argument(
        "--lyapunov",
        type=int,
        default=0,
        metavar="K",
        help="number of Lyapunov exponents (0: none)",
    )
    an.add_argument(
        "--interval",
        type=float,
        default=0.5,
        help="re-orthonormalisation interval [s] (default 0.5)",
    )
    an.add_argument(
        "--check",
        action="store_true",
        help="also the largest exponent from two nearby trajectories",
    )
    an.add_argument("--out", metavar="FILE.json", help="write the analysis (bogie.analysis)")
    an.add_argument("--html", metavar="FILE.html", help="write the figures")
    an.set_defaults(run=_analyze_command)

    co = commands.add_parser(
        "continue",
        help="Hopf point, root locus, and the tree of periodic branches from the Hopf point",
        description="Locate the Hopf point of the stationary solution (the linear critical "
        "speed); with --locus, the eigenvalues along the speed (root locus); with --from-hopf, "
        "the branch of periodic orbits born there (symmetric cycles, on the half-period map) "
        "with Floquet multipliers and its special points located (folds F and C, "
        "symmetry-breaking points D, period doublings PD, Neimark-Sacker points NS, flange "
        "grazings G), and the branches started at them (--switch). Exit status 0 on success, "
        "1 if the first branch stopped short of the range and the budget, 2 on bad input.",
    )
    _add_model_options(co)
    co.add_argument(
        "--hopf",
        action="store_true",
        help="locate the Hopf point (always done; the flag reads as intended)",
    )
    co.add_argument("--v-min", type=float, default=5.0, help="lowest speed [m/s] (default 5)")
    co.add_argument("--v-max", type=float, default=300.0, help="highest speed [m/s] (default 300)")
    co.add_argument("--locus", action="store_true", help="also the root locus over the range")
    co.add_argument("--step", type=float, default=1.0, help="root-locus speed step [m/s]")
    co.add_argument(
        "--from-hopf",
        action="store_true",
        help="continue the periodic orbits born at the Hopf point",
    )
    co.add_argument(
        "--from-speed",
        type=float,
        metavar="V",
        help="continue instead the periodic orbits through the attractor simulated at V [m/s] "
        "from --init (e.g. the asymmetric cycles beyond D)",
    )
    co.add_argument(
        "--init",
        default=DEFAULT_INITIAL_STATE,
        help=f"initial state for --from-speed (default {DEFAULT_INITIAL_STATE})",
    )
    co.add_argument(
        "--toward",
        default="up",
        choices=["up", "down"],
        help="first direction along the speed for --from-speed (default up)",
    )
    co.add_argument(
        "--max-points",
        type=int,
        default=600,
        help="most points of the periodic branches, in all (default 600)",
    )
    co.add_argument(
        "--switch",
        default="all",
        choices=list(SWITCHES),
        help="start new branches at symmetry-breaking points D (the two mirror-image asymmetric "
        "branches), at period doublings PD (the doubled branch), at both (default), or none",
    )
    co.add_argument("--quiet", action="store_true", help="no progress on stderr")
    co.add_argument("--out", metavar="FILE.json", help="write the results as JSON")
    co.add_argument(
        "--html",
        metavar="FILE.html",
        help="write the root locus (--locus) or the branches (--from-hopf, --from-speed)",
    )
    co.set_defaults(run=_continue_command)

    from bogie.studies.calibrate import QUANTITIES

    ca = commands.add_parser(
        "calibrate",
        help="fit unknown parameters to bifurcation values (published or measured)",
        description="Fit unknown parameters, within bounds, so that the model reproduces "
        "given bifurcation values in the weighted least-squares sense (scipy's trust-region "
        "reflective method; the Jacobian's columns in parallel on --workers processes). "
        "Quantities: " + "; ".join(f"{n} [{q.unit}]: {q.meaning}" for n, q in QUANTITIES.items())
        + ". The request comes from --spec (a JSON object, the body of the service's "
        "calibration job) and/or the options. With --log every evaluation is stored as it is "
        "made and a rerun resumes from them. Exit status 0 when converged, 1 when the "
        "budget ran out first, 2 on bad input.",
    )  # fmt: skip
    ca.add_argument("--spec", metavar="CALIB.json", help="the calibration request as JSON")
    ca.add_argument("--preset", default=None,
                    help="base parameter preset (default: the spec's, else reference)")  # fmt: skip
    ca.add_argument("--params", metavar="FILE.json",
                    help="JSON object of parameters replacing the preset's values")  # fmt: skip
    ca.add_argument("--unknown", action="append", default=[], metavar="NAME=LOW:HIGH[:SCALE]",
                    help="a parameter to fit, its bounds and scale (log, linear; default: "
                    "log where the bounds span a decade); repeat for several")  # fmt: skip
    ca.add_argument("--target", action="append", default=[],
                    metavar="QUANTITY[@SPEED]=VALUE[:WEIGHT]",
                    help="a value to reproduce: e.g. fold_speed=74.811:200, "
                    "base_frequency@125=3.896, hopf_type=subcritical; repeat")  # fmt: skip
    ca.add_argument("--prior", type=float, default=None,
                    help="weight of the pull toward the base values (default 0)")  # fmt: skip
    ca.add_argument("--v-min", type=float, default=None, help="lowest speed [m/s] (40)")
    ca.add_argument("--v-max", type=float, default=None, help="highest speed [m/s] (140)")
    ca.add_argument("--max-evaluations", type=int, default=None,
                    help="model evaluations the optimiser may make (200)")  # fmt: skip
    ca.add_argument("--tolerance", type=float, default=None,
                    help="the optimiser's ftol, xtol and gtol (default 1e-10)")  # fmt: skip
    ca.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    ca.add_argument("--log", metavar="FILE.jsonl",
                    help="store every evaluation; resume from it when it exists")  # fmt: skip
    ca.add_argument("--out", metavar="FILE.json",
                    help="write the result (bogie.calibration) with the evaluations")  # fmt: skip
    ca.set_defaults(run=_calibrate_command)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args: Any = build_parser().parse_args(argv)
    try:
        return int(args.run(args))
    except BogieError as exc:
        print(f"bogie: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
