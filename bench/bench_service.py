"""What the service costs over the core: the same sweep computed by the core on a
pool of 2 worker processes (the baseline, measured in the same run), and submitted to a real
``bogie-lab serve`` on loopback with 2 workers, streamed to 1 and to 50 listening clients,
from the job's creation to its end as the server records them (every record stored in SQLite
and sent to each listener; the listeners' process is started, and its start-up done, first).

The sweep is that of bench/bench_sweep.py: 200 speeds, 88.0 to 97.95 m/s, 3 s + 5 s each.
Prints each time, best of N, and the ratio to the baseline.

With ``--hostile``: ``GET /health``'s latency (p50, p99, max; the aim is a p99 under 100 ms)
on a server with a token and the default limits, polled with the token every 10 ms, quiet (the
baseline, measured in the same run) and while hostile clients, from a process of their own,
send: 1000 connections their headers a byte every 0.2 s (cut off after BOGIE_HEADER_TIMEOUT_S),
60 bodies without the token of 60,000 keys or larger, 6 at a time, and both at once.

    .venv/bin/python bench/bench_service.py [--repeats N] [--hostile]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests.app.live: the server

import httpx2
import numpy as np

import bogie
from bogie.dynamics.executors import ProcessExecutor
from bogie.studies.sweep import SweepOptions, sweep
from tests.app.hostile import hostile_load
from tests.app.live import LiveServer, listen

V_START, V_END, DV, TRANSIENT, RECORD = 88.0, 97.95, 0.05, 3.0, 5.0
JOB = {
    "kind": "sweep",
    "v_start": V_START,
    "v_end": V_END,
    "dv": DV,
    "transient": TRANSIENT,
    "record": RECORD,
    "disturbance": {"yw1": 0.012},
}


def core(pool: ProcessExecutor) -> float:
    started = time.perf_counter()
    params = bogie.presets.get("reference")
    records = list(
        sweep(
            params,
            SweepOptions(
                v_start=V_START,
                v_end=V_END,
                dv=DV,
                transient=TRANSIENT,
                record=RECORD,
                disturbance={"yw1": 0.012},
            ),
            executor=pool,
        )
    )
    assert len(records) == 200
    return time.perf_counter() - started


def _listen_when_told(url: str, jobs: Any, clients: int, out: str) -> None:
    """(A process started ahead, so that its start-up is not timed) listen to the job whose
    id arrives on ``jobs``."""
    listen(url, jobs.get(), clients, out, 10)


def service(server: LiveServer, clients: int, folder: Path) -> float:
    """Seconds from the job's creation to its end, as the server recorded them, with
    ``clients`` listening to the whole stream."""
    out = folder / f"listeners-{clients}.json"
    context = multiprocessing.get_context("spawn")
    jobs = context.Queue()
    listeners = context.Process(
        target=_listen_when_told, args=(server.url, jobs, clients, str(out))
    )
    listeners.start()
    time.sleep(3.0)  # its imports done
    job = httpx2.post(f"{server.url}/api/v1/jobs", json=JOB, timeout=30).json()
    jobs.put(job["id"])
    listeners.join(300)
    received = json.loads(out.read_text())
    assert all(r["ids"] == list(range(1, 201)) for r in received), "a record went missing"
    final = httpx2.get(f"{server.url}/api/v1/jobs/{job['id']}", timeout=30).json()
    return float(final["finished"] - final["created"])


TOKEN = "a-token-for-the-benchmark"
QUIET_S = 5.0


def health_latencies(server: LiveServer, load: Any | None) -> tuple[list[float], list[int | str]]:
    """/health's latencies [s] and statuses (or the transport error's name: a timeout after
    30 s), polled every 10 ms while ``load`` (a started process) runs, or for QUIET_S."""
    latencies: list[float] = []
    statuses: list[int | str] = []
    started = time.monotonic()
    with server.client(headers={"Authorization": f"Bearer {TOKEN}"}) as http:
        while load.is_alive() if load is not None else time.monotonic() - started < QUIET_S:
            tick = time.perf_counter()
            try:
                statuses.append(http.get("/api/v1/health").status_code)
            except httpx2.TransportError as exc:
                statuses.append(type(exc).__name__)
            latencies.append(time.perf_counter() - tick)
            time.sleep(0.01)
    return latencies, statuses


def hostile(folder: Path) -> None:
    server = LiveServer(folder / "hostile.sqlite", workers=1, BOGIE_TOKEN=TOKEN).start()
    rows = []
    try:
        rows.append(("quiet (baseline)", *health_latencies(server, None), None))
        context = multiprocessing.get_context("spawn")
        for label, slow, bodies in (
            ("1000 slow-header connections", 1000, 0),
            ("60 oversized bodies, no token", 0, 60),
            ("both at once", 1000, 60),
        ):
            out = folder / "hostile.json"
            load = context.Process(
                target=hostile_load, args=(server.url, server.port, slow, bodies, str(out), 10)
            )
            load.start()
            latencies, statuses = health_latencies(server, load)
            load.join(30)
            rows.append((label, latencies, statuses, json.loads(out.read_text())))
    finally:
        server.stop()
    baseline = float(np.percentile(rows[0][1], 99))
    print("GET /api/v1/health on 1 worker, polled every 10 ms (the aim: p99 under 100 ms):")
    for label, latencies, statuses, answers in rows:
        p50, p99 = np.percentile(latencies, [50, 99])
        answered = ""
        if answers is not None:  # (None: a hostile client got no answer at all)
            hostile_statuses = sorted(set(answers["slow"] + answers["bodies"]), key=str)
            answered = f"; the hostile ones {hostile_statuses}"
        print(
            f"  {label:31s} {len(latencies):5d} requests, p50 {p50 * 1e3:6.1f} ms, p99 "
            f"{p99 * 1e3:6.1f} ms ({p99 / baseline:4.1f} x), max {max(latencies) * 1e3:6.1f} "
            f"ms, statuses {sorted(set(statuses), key=str)}{answered}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--hostile", action="store_true", help="/health under hostile clients")
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="bench-service-"))
    if args.hostile:
        hostile(folder)
        return
    with ProcessExecutor(2) as pool:
        core(pool)  # warm the workers
        baseline = min(core(pool) for _ in range(args.repeats))
    server = LiveServer(folder / "jobs.sqlite", workers=2).start()
    try:
        service(server, 1, folder)  # warm the workers
        times = {n: min(service(server, n, folder) for _ in range(args.repeats)) for n in (1, 50)}
    finally:
        server.stop()
    print(f"200-speed sweep on 2 workers, best of {args.repeats}:")
    print(f"  core (baseline):              {baseline:6.2f} s")
    for clients, elapsed in times.items():
        print(
            f"  service, {clients:2d} listening clients: {elapsed:6.2f} s  "
            f"({elapsed / baseline:.2f} x the baseline)"
        )


if __name__ == "__main__":
    main()
