# Mutual TLS between the service, the scheduler and the workers, on top of compose.dask.yaml:
#   BOGIE_DASK_TLS_DIR=/path/to/dask-tls docker compose -f compose.yaml -f compose.dask.yaml \
#       -f compose.dask-tls.yaml up --scale worker=4
# The directory holds ca.pem (a CA of this cluster's own), and dask.pem and dask.key (a
# certificate it signed, and its key, readable by the image's user, uid 10001). Every
# connection then needs a certificate of that CA, both ways, and plain TCP is refused: the CA is
# the shared secret. Keep the directory out of the repository and the build context.
x-dask-tls: &dask-tls
  DASK_DISTRIBUTED__COMM__REQUIRE_ENCRYPTION: "True"
  DASK_DISTRIBUTED__COMM__TLS__CA_FILE: /run/dask-tls/ca.pem
  DASK_DISTRIBUTED__COMM__TLS__SCHEDULER__CERT: /run/dask-tls/dask.pem
  DASK_DISTRIBUTED__COMM__TLS__SCHEDULER__KEY: /run/dask-tls/dask.key
  DASK_DISTRIBUTED__COMM__TLS__WORKER__CERT: /run/dask-tls/dask.pem
  DASK_DISTRIBUTED__COMM__TLS__WORKER__KEY: /run/dask-tls/dask.key
  DASK_DISTRIBUTED__COMM__TLS__CLIENT__CERT: /run/dask-tls/dask.pem
  DASK_DISTRIBUTED__COMM__TLS__CLIENT__KEY: /run/dask-tls/dask.key

x-dask-tls-volume: &dask-tls-volume
  "${BOGIE_DASK_TLS_DIR:?set BOGIE_DASK_TLS_DIR to the directory of ca.pem, dask.pem, dask.key}:/run/dask-tls:ro"

services:
  bogie-lab:
    environment:
      <<: *dask-tls
      BOGIE_DASK_SCHEDULER: "tls://scheduler:8786"
    volumes:
      - *dask-tls-volume
  scheduler:
    command: [".venv/bin/dask", "scheduler", "--protocol", "tls", "--port", "8786",
              "--no-dashboard"]
    environment: *dask-tls
    volumes:
      - *dask-tls-volume
  worker:
    command: [".venv/bin/dask", "worker", "tls://scheduler:8786", "--nthreads", "1"]
    environment: *dask-tls
    volumes:
      - *dask-tls-volume
