"""What the service costs over the core: the same sweep computed by the core on a
pool of 2 worker processes (the baseline, measured in the same run), and submitted to a real
``bogie-lab serve`` on loopback with 2 workers, streamed to 1 and to 50 listening clients,
from the job's creation to its end as the server records them (every record stored in SQLite
and sent to each listener; the listeners' process is started, and its start-up done, first).

The sweep is that of bench/bench_sweep.py: 200 speeds, 88.0 to 97.95 m/s, 3 s + 5 s each.
Prints each time, best of N, and the ratio to the baseline.

    .venv/bin/python bench/bench_service.py [--repeats N]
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

import bogie
from bogie.dynamics.executors import ProcessExecutor
from bogie.studies.sweep import sweep
from tests.app.live import LiveServer, listen

V_START, V_END, DV, TRANSIENT, RECORD = 88.0, 97.95, 0.05, 3.0, 5.0
JOB = {"kind": "sweep", "v_start": V_START, "v_end": V_END, "dv": DV, "transient": TRANSIENT,
       "record": RECORD, "disturbance": {"yw1": 0.012}}  # fmt: skip


def core(pool: ProcessExecutor) -> float:
    started = time.perf_counter()
    params = bogie.presets.get("reference")
    records = list(sweep(params, V_START, V_END, DV, transient=TRANSIENT, record=RECORD,
                         disturbance=bogie.state(yw1=0.012), executor=pool))  # fmt: skip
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
    listeners = context.Process(target=_listen_when_told,
                                args=(server.url, jobs, clients, str(out)))  # fmt: skip
    listeners.start()
    time.sleep(3.0)  # its imports done
    job = httpx2.post(f"{server.url}/api/v1/jobs", json=JOB, timeout=30).json()
    jobs.put(job["id"])
    listeners.join(300)
    received = json.loads(out.read_text())
    assert all(r["ids"] == list(range(1, 201)) for r in received), "a record went missing"
    final = httpx2.get(f"{server.url}/api/v1/jobs/{job['id']}", timeout=30).json()
    return float(final["finished"] - final["created"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="bench-service-"))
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
