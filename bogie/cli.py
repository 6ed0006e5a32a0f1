"""The ``bogie`` command line: one subcommand per registered study (``bogie.studies.registry``),
its options derived from the study's options model. Exit status 0 on success, 1 on a
numerical failure (or a calibration whose budget ran out first), 2 on bad input."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import time
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError
from pydantic.fields import FieldInfo

from bogie.errors import BogieError, ConvergenceError, InputError, IntegrationError, ParameterError
from bogie.model.params import BogieParams
from bogie.studies import registry
from bogie.studies.options import (
    Flags,
    ParameterFile,
    ParamsSpec,
    error_text,
    read_parameter_file,
)
from bogie.studies.record_log import RecordLog
from bogie.studies.registry import Record, Study

# Flags of the command line only: what the adapter does with the study's result.
ADAPTER = set("preset params server spec workers resume out csv html json quiet".split())
TOKEN_VARIABLE = "BOGIE_TOKEN"  # the token --server sends (the service's own variable's name)
DEPRECATED = {  # old flag -> what replaces it (None: the default now, the flag is ignored)
    "continue": {"--from-hopf": None, "--hopf": "bogie stationary", "--locus": "bogie stationary"},
}


def read_json(name: str, what: str) -> Any:
    path = Path(name)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from exc
    except json.JSONDecodeError as exc:
        raise InputError(f"{what} {path} is not valid JSON: {exc}") from exc


def _flags(info: FieldInfo) -> Flags:
    return next((m for m in info.metadata if isinstance(m, Flags)), Flags())


def _add_field(command: argparse.ArgumentParser, name: str, info: FieldInfo) -> None:
    """One option of the study as flags: ``--name-with-dashes`` and its older aliases."""
    flags = _flags(info)
    names = [f"--{name.replace('_', '-')}", *flags.aliases]
    shown = (
        "required"
        if info.is_required()
        else ("default: " + _shown(info.get_default(call_default_factory=True)))
    )
    help_text = f"{info.description or name} ({shown})"
    kind = info.annotation
    common: dict[str, Any] = {"dest": name, "default": argparse.SUPPRESS, "help": help_text}
    if kind is bool:
        command.add_argument(*names, action=argparse.BooleanOptionalAction, **common)
        if flags.negative:
            command.add_argument(
                flags.negative,
                dest=name,
                action="store_false",
                default=argparse.SUPPRESS,
                help=f"the same as --no-{name.replace('_', '-')}",
            )
        return
    if flags.parse is not None or flags.repeat:
        action = "append" if flags.repeat else "store"
        command.add_argument(*names, action=action, metavar=flags.metavar, **common)
        return
    choices = typing.get_args(kind) if typing.get_origin(kind) is typing.Literal else None
    number = next((t for t in (int, float) if kind is t or t in typing.get_args(kind)), None)
    command.add_argument(*names, type=number or str, choices=choices, **common)


def _shown(value: Any) -> str:
    if isinstance(value, dict):
        return ",".join(f"{k}={v}" for k, v in value.items()) or "none"
    if isinstance(value, list):
        return ",".join(map(str, value))
    return str(value)


def _add_study(commands: Any, study: Study) -> None:
    command = commands.add_parser(
        study.cli_name,
        help=study.title,
        description=f"{study.description} Exit status 0 on success, 1 on a numerical failure, "
        "2 on bad input.",
    )
    default = ParamsSpec.model_fields["preset"].default
    command.add_argument(
        "--preset",
        help=f"parameter preset: a shipped one, or with --server a user preset of that service "
        f"(default: {default})",
    )
    command.add_argument(
        "--params",
        metavar="FILE.json",
        help="parameters replacing the preset's: a JSON object of values by name, or a "
        "parameter set (the dashboard editor's Export JSON, {name, description, values}: its "
        "name chooses the preset where --preset is not given)",
    )
    command.add_argument(
        "--server",
        metavar="URL",
        help="read the preset --preset NAME (a user preset, or a shipped one) from the service "
        f"at URL; the token of a closed service from ${TOKEN_VARIABLE}",
    )
    command.add_argument(
        "--spec",
        metavar="REQUEST.json",
        help="the request as JSON (the body of the service's job); the other options override it",
    )
    for name, info in study.options.model_fields.items():
        if name in ADAPTER - {"params"}:
            raise TypeError(f"study {study.name}: option {name} is a flag of the command line")
        if name != "params":
            _add_field(command, name, info)
    command.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    command.add_argument(
        "--resume",
        "--log",
        metavar="FILE.jsonl",
        help="store every record as it is made; a rerun of the same request resumes after them",
    )
    command.add_argument("--out", metavar="FILE.json", help="write the result document")
    command.add_argument("--csv", metavar="FILE.csv", help="write the points as CSV")
    if study.figure is not None:
        command.add_argument("--html", metavar="FILE.html", help="write the interactive figure")
    command.add_argument("--json", action="store_true", help="print the document as JSON only")
    command.add_argument("--quiet", action="store_true", help="no progress on stderr")
    for flag in DEPRECATED.get(study.cli_name, {}):
        command.add_argument(
            flag, action="store_true", default=False, dest=f"old_{flag[2:]}", help=argparse.SUPPRESS
        )
    command.set_defaults(study=study)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bogie", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    for study in registry.studies().values():
        _add_study(commands, study)
    return parser


def server_preset(url: str, name: str) -> dict[str, Any]:
    """The preset ``name`` as the service at ``url`` describes it (``GET /presets/NAME``),
    read with the token in $BOGIE_TOKEN where it is set; an InputError where the service
    has no such preset, refuses the read or does not answer."""
    from bogie.client import Client, ServiceError, ServiceUnreachable

    try:
        with Client(url, token=os.environ.get(TOKEN_VARIABLE) or None) as client:
            return client.preset(name)
    except (ServiceError, ServiceUnreachable) as exc:
        raise InputError(f"--server {url} --preset {name}: {exc}") from exc


def request(study: Study, args: argparse.Namespace) -> BaseModel:
    """The study's options: the --spec file, then the flags given, then the model's
    defaults; a bad value is an InputError naming its flag (and, for the bogie's parameters,
    its field where the file or the service has it)."""
    data: dict[str, Any] = {}
    if args.spec:
        data = read_json(args.spec, f"{study.name} spec")
        if not isinstance(data, dict):
            raise InputError(f"{study.name} spec {args.spec} must hold a JSON object")
        if "values" in data and "values" not in study.options.model_fields:
            raise InputError(
                f"{study.name} spec {args.spec} holds a parameter set (values by name, as the "
                f"dashboard editor's Export JSON writes it), not a request: give it as --params "
                f"{args.spec}"
            )
        data.pop("kind", None)
    params = dict(data.get("params") or {})
    sources: list[tuple[str, ParameterFile]] = []
    if args.server is not None:
        if args.preset is None:
            raise InputError(f"--server {args.server} reads a preset: give its --preset NAME")
        answer = server_preset(args.server, args.preset)
        label = f"--server {args.server} --preset {args.preset}"
        read = read_parameter_file({"name": args.preset, "values": answer["values"]}, params)
        sources.append((label, read))
        params = read.params
    elif args.preset is not None:
        params["preset"] = args.preset
    if args.params is not None:
        document = read_json(args.params, "parameter file")
        try:
            read = read_parameter_file(document, params, preset_given=args.preset is not None)
        except InputError as exc:
            raise ParameterError(f"--params {args.params}: {exc}") from None
        sources.append((f"--params {args.params}", read))
        params = read.params
    if params:
        data["params"] = params
    for name, info in study.options.model_fields.items():
        if name != "params" and name in vars(args):
            value, flags = vars(args)[name], _flags(info)
            if flags.repeat:  # added to the --spec file's items
                data[name] = [*data.get(name, []), *(flags.parse(v) for v in value)]  # type: ignore[misc]
            else:
                data[name] = flags.parse(value) if flags.parse else value
    try:
        return study.parse(data)
    except ValidationError as exc:
        messages = (_message(e, sources, args.spec) for e in exc.errors())
        raise InputError("; ".join(messages)) from None


def _message(error: Any, sources: Sequence[tuple[str, ParameterFile]], spec: str | None) -> str:
    """One validation error in the words of the command line: the flag, and the field where
    the file or the service has it (``--params FILE: values.kpy: ...; got 'abc'``)."""
    where = [str(part) for part in error["loc"]]
    if not where:  # (a rule over several options: its words name them)
        return error_text(error)
    if where[:1] != ["params"]:
        name = "--" + where[0].replace("_", "-")
        detail = ".".join(where[1:])
        return f"{name}{' ' + detail if detail else ''}: {error_text(error)}"
    for label, read in reversed(sources):  # (a file's values replace the service's)
        field = read.located(where[1:])
        if field == "" and error_text(error).startswith("invalid BogieParams"):
            each = read.value_errors()  # (one error for them all: one for each field)
            located = ({**e, "loc": ("params", *e["loc"])} for e in each)
            if each:
                return "; ".join(_message(e, sources, spec) for e in located)
        if field is not None:
            return f"{label}: {field + ': ' if field else ''}{_described(error, where[-1])}"
    if spec is not None and where[1:2] in (["overrides"], ["values"]):
        return f"--spec {spec}: {'.'.join(where)}: {_described(error, where[-1])}"
    text = error_text(error)
    if text.startswith("unknown preset"):
        text += " (a user preset is read from its service: --server URL)"
    return f"--preset: {text}"


def _described(error: Any, name: str) -> str:
    """An error of a parameter's value: the rule, what the parameter allows, what was given."""
    text = error_text(error)
    info = BogieParams.model_fields.get(name)
    extra = info.json_schema_extra if info is not None else None
    if isinstance(extra, dict) and error["type"] != "extra_forbidden":
        text += f" (allowed: {extra.get('allowed')} [{extra.get('unit')}])"
    given = error.get("input")
    if error["type"] not in ("missing", "extra_forbidden") and not isinstance(given, dict | list):
        text += f"; got {given!r}"
    return text


class Progress:
    """Units done, rate and ETA on stderr: one updating line on a terminal, else a line per
    tenth of the work."""

    def __init__(self, study: Study, total: int, enabled: bool = True) -> None:
        self.study, self.total, self.done, self.enabled = study, max(total, 1), 0, enabled
        self.started, self.live, self._next_report = time.perf_counter(), sys.stderr.isatty(), 0.1

    def update(self) -> None:
        self.done += 1
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.started
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = max(self.total - self.done, 0) / rate if rate > 0 else 0.0
        line = (
            f"{self.study.cli_name}: {self.done}/{self.total} {self.study.unit} "
            f"({100 * self.done / self.total:.0f}%), {rate:.1f} {self.study.unit}/s, "
            f"ETA {int(eta) // 60}:{int(eta) % 60:02d}"
        )
        if self.live:
            print(f"\r{line:<100}", end="", file=sys.stderr, flush=True)
        elif self.done / self.total >= self._next_report or self.done == self.total:
            print(line, file=sys.stderr, flush=True)
            self._next_report += 0.1

    def close(self) -> None:
        if self.enabled and self.live and self.done:
            print(file=sys.stderr)


def run_study(study: Study, args: argparse.Namespace) -> int:
    from bogie.dynamics.executors import ProcessExecutor, SerialExecutor

    for flag, replacement in DEPRECATED.get(study.cli_name, {}).items():
        if getattr(args, f"old_{flag[2:]}", False):
            if replacement is not None:
                raise InputError(f"{flag} has moved: use {replacement}")
            print(f"bogie: {flag} is deprecated (the default now)", file=sys.stderr)
    options = request(study, args)
    if args.workers < 1:
        raise InputError(f"--workers must be >= 1; got {args.workers}")
    log = RecordLog(Path(args.resume), study.name, options) if args.resume else None
    records = log.stored() if log else []
    if records:
        print(f"resuming after {len(records)} stored records", flush=True)
    cost = study.cost(options)
    progress = Progress(
        study, cost.progress, enabled=cost.progress > 1 and not (args.quiet or args.json)
    )
    started, status = time.perf_counter(), 0
    executor = ProcessExecutor(args.workers) if args.workers > 1 else SerialExecutor()
    with contextlib.closing(executor), RecordLog.appending(log, fresh=not records) as write:
        try:
            for record in study.run(options, executor, list(records)):
                records.append(record)
                write(record)
                line = study.note(record)
                if line is not None and not args.json:
                    print(line, flush=True)
                if study.counts(record):
                    progress.update()
        except (IntegrationError, ConvergenceError) as exc:
            if not records:  # nothing computed: the request cannot be (e.g. no Hopf point)
                raise
            # A numerical failure after some records: they are kept and written.
            print(f"bogie: {exc}", file=sys.stderr)
            status = 1
        finally:
            progress.close()
    wall = time.perf_counter() - started
    document = study.document(options, records)
    _write_outputs(study, args, options, document, records)
    if args.json:
        print(json.dumps(document))
    else:
        print(study.summary(document))
        rate = (
            f" ({cost.simulated_seconds / wall:.0f} simulated s per s)"
            if cost.simulated_seconds and wall > 0
            else ""
        )
        print(f"wall time {wall:.3f} s{rate}{_compile_note()}")
    return 1 if status or study.failed(document) else 0


def _write_outputs(
    study: Study,
    args: argparse.Namespace,
    options: Any,
    document: Record,
    records: Sequence[Record],
) -> None:
    if args.out:
        Path(args.out).write_text(json.dumps(document) + "\n", encoding="utf-8")
    if args.csv and study.csv is not None:
        Path(args.csv).write_text(study.csv(options, records), encoding="utf-8")
    if getattr(args, "html", None) and study.figure is not None:
        from bogie.studies.figures import to_html

        figures = study.figure(document)
        figures = figures if isinstance(figures, list) else [figures]
        title = f"bogie-lab {study.name} ({options.params.preset})"
        Path(args.html).write_text(to_html(figures[0], title, *figures[1:]), encoding="utf-8")


def _compile_note() -> str:
    """Say so when this process compiled the integrator (the first run after an install)."""
    from bogie.dynamics.rk import integrate_compiled

    compiled = sum(integrate_compiled.stats.cache_misses.values())
    return "; includes compiling the integrator, a one-time cost" if compiled else ""


def main(argv: Sequence[str] | None = None) -> int:
    args: Any = build_parser().parse_args(argv)
    try:
        return run_study(args.study, args)
    except BogieError as exc:
        print(f"bogie: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
