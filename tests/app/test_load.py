"""Load, bounded, against loopback: 50 clients stream one running sweep while 20 more jobs
are submitted; every client receives every record, and ``GET /jobs/{id}`` stays fast."""

from __future__ import annotations

import json
import multiprocessing
import time
from pathlib import Path

import numpy as np
import pytest

from tests.app.live import LiveServer, listen

pytestmark = pytest.mark.slow
CLIENTS, MORE_JOBS = 50, 20
# The 50 clients stand in for remote ones: their process (parsing 8000 events a second) runs
# at a lower priority, so that on this two-core machine it does not take the server's processor.
LISTENER_NICENESS = 10
STREAMED = {
    "kind": "sweep",
    "v_start": 80.0,
    "v_end": 120.0,
    "dv": 0.05,
    "transient": 3.0,
    "record": 5.0,
}  # fmt: skip  (801 speeds, some 6 s on two workers)
SMALL = {"kind": "sweep", "v_start": 90.0, "v_end": 91.0, "dv": 0.1, "transient": 1.0,
         "record": 1.0}  # fmt: skip


def test_fifty_listeners_and_twenty_submissions(tmp_path: Path) -> None:
    server = LiveServer(tmp_path / "jobs.sqlite").start()
    try:
        with server.client() as http:
            job = http.post("/api/v1/jobs", json=STREAMED).json()
            out = tmp_path / "listeners.json"
            arguments = (server.url, job["id"], CLIENTS, str(out), LISTENER_NICENESS)
            listeners = multiprocessing.get_context("spawn").Process(target=listen, args=arguments)
            listeners.start()
            latencies, submitted = [], []
            started = time.monotonic()
            while listeners.is_alive() and time.monotonic() - started < 240:
                if len(submitted) < MORE_JOBS:
                    submitted.append(http.post("/api/v1/jobs", json=SMALL).json()["id"])
                tick = time.perf_counter()
                response = http.get(f"/api/v1/jobs/{job['id']}")
                latencies.append(time.perf_counter() - tick)
                assert response.status_code == 200
                time.sleep(0.005)  # a GET every 5 ms or so: the percentiles rest on ~1000
            listeners.join(10)
            final = http.get(f"/api/v1/jobs/{job['id']}").json()
            others = [http.get(f"/api/v1/jobs/{k}").json()["status"] for k in submitted]
    finally:
        server.stop()
    received = json.loads(out.read_text())
    assert final["status"] == "succeeded" and final["records"] == 801
    assert len(received) == CLIENTS
    for client in received:
        assert client["ids"] == list(range(1, 802)) and client["end"]["status"] == "succeeded"
    assert len(submitted) == MORE_JOBS and all(s in ("queued", "running", "succeeded")
                                                for s in others)  # fmt: skip
    p50, p99 = np.percentile(latencies, [50, 99]) * 1e3
    print(
        f"\nGET /jobs/{{id}} while {CLIENTS} clients streamed {final['records']} records and "
        f"{MORE_JOBS} jobs were submitted: {len(latencies)} requests, p50 {p50:.1f} ms, "
        f"p99 {p99:.1f} ms, max {max(latencies) * 1e3:.1f} ms; stream took "
        f"{final['elapsed']:.1f} s"
    )
    assert p99 < 100.0
