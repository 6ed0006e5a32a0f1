"""The bogie-lab service: the job lifecycle (``app.jobs.lifecycle``, a pure
state machine) and the durable job store (``app.jobs.store``: SQLite file and in-memory). The
FastAPI jobs API, the worker pool and the event streams build on them.
"""
