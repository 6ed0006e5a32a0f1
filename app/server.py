"""``bogie-lab serve``: run the service with uvicorn (settings from ``BOGIE_*`` variables; the
options here override them)."""

from __future__ import annotations

import argparse
from collections.abc import Sequence


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bogie-lab", description="Run the bogie-lab service.")
    parser.add_argument("command", choices=["serve"], help="what to do")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on")
    parser.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    parser.add_argument("--database", help="SQLite file (BOGIE_DATABASE)")
    parser.add_argument("--workers", type=int, help="worker processes (BOGIE_WORKERS)")
    args = parser.parse_args(argv)

    import uvicorn

    from app.main import create_app
    from app.settings import load_settings

    overrides = {k: v for k, v in (("database", args.database), ("workers", args.workers))
                 if v is not None}  # fmt: skip
    app = create_app(load_settings(**overrides))
    # Streams last as long as their jobs: on a stop, give them a few seconds, then close them
    # (clients reconnect with Last-Event-ID; the jobs are resumed on the next start).
    uvicorn.run(app, host=args.host, port=args.port, log_level="info",
                timeout_graceful_shutdown=3)  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
