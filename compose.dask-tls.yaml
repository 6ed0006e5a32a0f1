# Mutual TLS between the service, the scheduler and the workers, on top of compose.dask.yaml:
#   BOGIE_DASK_TLS_DIR=/path/to/dask-tls docker compose -f compose.yaml -f compose.dask.yaml \
#       -f compose.dask-tls.yaml up --scale worker=4
# The directory holds ca.pem (a CA of this cluster's own) and, for each role, a certificate it
# signed and its key (readable by the image's user, uid 10001): scheduler.pem and scheduler.key,
# worker.pem and worker.key, client.pem and client.key (the service, a client of the cluster).
# Every connection then needs a certificate of that CA, both ways, and plain TCP is refused.
# Each container mounts the CA and its own role's pair only: the service, which faces the
# network, holds no key of the scheduler or the workers. Keep the directory (and the CA's key
# above all) out of the repository and the build context.
x-dask-tls: &dask-tls
  DASK_DISTRIBUTED__COMM__REQUIRE_ENCRYPTION: "True"
  DASK_DISTRIBUTED__COMM__TLS__CA_FILE: /run/dask-tls/ca.pem

x-dask-ca: &dask-ca
  "${BOGIE_DASK_TLS_DIR:?set BOGIE_DASK_TLS_DIR to the directory of ca.pem and each role's certificate and key}/ca.pem:/run/dask-tls/ca.pem:ro"

services:
  bogie-lab:
    environment:
      <<: *dask-tls
      DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT: /run/dask-tls/client.pem
      DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY: /run/dask-tls/client.key
      BOGIE_DASK_SCHEDULER: "tls://scheduler:8786"
    volumes:
      - *dask-ca
      - "${BOGIE_DASK_TLS_DIR}/client.pem:/run/dask-tls/client.pem:ro"
      - "${BOGIE_DASK_TLS_DIR}/client.key:/run/dask-tls/client.key:ro"
  scheduler:
    command: [".venv/bin/dask", "scheduler", "--protocol", "tls", "--port", "8786",
              "--no-dashboard"]
    environment:
      <<: *dask-tls
      DASK_DISTRIBUTED__COMM__TLS__SCHEDULER__CERT: /run/dask-tls/scheduler.pem
      DASK_DISTRIBUTED__COMM__TLS__SCHEDULER__KEY: /run/dask-tls/scheduler.key
    volumes:
      - *dask-ca
      - "${BOGIE_DASK_TLS_DIR}/scheduler.pem:/run/dask-tls/scheduler.pem:ro"
      - "${BOGIE_DASK_TLS_DIR}/scheduler.key:/run/dask-tls/scheduler.key:ro"
  worker:
    command: [".venv/bin/dask", "worker", "tls://scheduler:8786", "--nthreads", "1"]
    environment:
      <<: *dask-tls
      DASK_DISTRIBUTED__COMM__TLS__WORKER__CERT: /run/dask-tls/worker.pem
      DASK_DISTRIBUTED__COMM__TLS__WORKER__KEY: /run/dask-tls/worker.key
    volumes:
      - *dask-ca
      - "${BOGIE_DASK_TLS_DIR}/worker.pem:/run/dask-tls/worker.pem:ro"
      - "${BOGIE_DASK_TLS_DIR}/worker.key:/run/dask-tls/worker.key:ro"
