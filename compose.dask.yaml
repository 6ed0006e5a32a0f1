# Adds a Dask scheduler and workers; the service sends its jobs there.
services:
  bogie-lab:
    environment:
      BOGIE_DASK_SCHEDULER: "tcp://scheduler:8786"
    depends_on:
      - scheduler
  scheduler:
    image: bogie-lab
    command: [".venv/bin/dask", "scheduler", "--port", "8786", "--dashboard-address", ":8787"]
    ports:
      - "8787:8787"
  worker:
    image: bogie-lab
    command: [".venv/bin/dask", "worker", "tcp://scheduler:8786", "--nthreads", "1"]
    depends_on:
      - scheduler
