"""The ``bogie`` command line: ``bogie simulate ...`` (more subcommands come with sweeps,
analyses and continuation)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from bogie.errors import BogieError, InputError, ParameterError
from bogie.model import presets
from bogie.model.params import BogieParams
from bogie.model.system import state
from bogie.studies.simulate import SimulationResult, simulate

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
            f"wall time {wall:.3f} s ({rate:.0f} simulated s per s)",
        ]
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bogie", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)

    sim = commands.add_parser(
        "simulate",
        help="integrate the bogie at one speed",
        description="Integrate the bogie at constant speed and locate its Sigma1/Sigma2 "
        "crossings. Exit status 0 on success, 1 on numerical failure, 2 on bad input.",
    )
    sim.add_argument("--preset", default="reference", help="parameter preset (default: reference)")
    sim.add_argument(
        "--params",
        metavar="FILE.json",
        help="JSON object of parameters replacing the preset's values",
    )
    sim.add_argument("--speed", type=float, required=True, help="forward speed V [m/s]")
    sim.add_argument("--t-end", type=float, required=True, help="simulated time [s]")
    sim.add_argument(
        "--init",
        default=DEFAULT_INITIAL_STATE,
        help=f"initial state as name=value,... the rest zero "
        f"(default: {DEFAULT_INITIAL_STATE}, in m, rad, m/s, rad/s)",
    )
    sim.add_argument("--method", default="DOP853", choices=["DOP853", "DOP5"])
    sim.add_argument("--rtol", type=float, default=1e-8)
    sim.add_argument("--atol", type=float, default=1e-12)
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
