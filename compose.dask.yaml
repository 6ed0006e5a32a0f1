# Adds a Dask scheduler and workers; the service sends its jobs there.
#
# Dask's protocol carries pickled tasks: whatever reaches the scheduler (8786) can run code in
# the workers. The scheduler and the workers are therefore only on the network "dask", which
# is internal (no route out, no published port); the service joins it beside the default
# network its port is published on. No dashboard (8787): the image has no bokeh, and nothing is
# published for it. compose.dask-tls.yaml adds TLS with certificates from a private CA.
services:
  bogie-lab:
    environment:
      BOGIE_DASK_SCHEDULER: "tcp://scheduler:8786"
    networks:
      - default
      - dask
    depends_on:
      - scheduler
  scheduler:
    image: bogie-lab
    command: [".venv/bin/dask", "scheduler", "--port", "8786", "--no-dashboard"]
    networks:
      - dask
  worker:
    image: bogie-lab
    command: [".venv/bin/dask", "worker", "tcp://scheduler:8786", "--nthreads", "1"]
    networks:
      - dask
    depends_on:
      - scheduler

networks:
  dask:
    internal: true
