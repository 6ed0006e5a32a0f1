# docker compose up: the dashboard on http://127.0.0.1:8000, jobs in the volume bogie-data.
# With a Dask cluster: docker compose -f compose.yaml -f compose.dask.yaml up --scale worker=4
#
# The port is published on this machine's loopback address only; BOGIE_PUBLISH_HOST=0.0.0.0 (or
# another address) publishes it beyond, and then the service refuses to start without a token:
# the container listens on 0.0.0.0, and --published-host tells the server where it can really be
# reached. Change the address with the variable, not by editing the ports.
#
# The token is a compose secret, never in the environment (which `docker inspect` shows):
# BOGIE_TOKEN_FILE names a file of this machine holding it (readable by the image's user, uid
# 10001), mounted at /run/secrets/bogie-token; unset, the secret is empty: no token. Beyond
# loopback, browsers send the name they reached the service by: list it in BOGIE_ALLOWED_HOSTS
# (a JSON list; unset, the loopback names). BOGIE_MEMORY_LIMIT caps the container's memory.
services:
  bogie-lab:
    build: .
    image: bogie-lab
    command: [".venv/bin/bogie-lab", "serve", "--host", "0.0.0.0", "--port", "8000",
              "--published-host", "${BOGIE_PUBLISH_HOST:-127.0.0.1}"]
    ports:
      - "${BOGIE_PUBLISH_HOST:-127.0.0.1}:8000:8000"
    environment:
      BOGIE_WORKERS: "${BOGIE_WORKERS:-2}"
      BOGIE_TOKEN_FILE: /run/secrets/bogie-token  # empty: no token, allowed only on loopback
      BOGIE_ALLOWED_HOSTS:  # passed when set here, else the service's default
    secrets:
      - bogie-token
    mem_limit: "${BOGIE_MEMORY_LIMIT:-4g}"
    volumes:
      - bogie-data:/data
    restart: unless-stopped
    stop_grace_period: 20s  # streams close after 3 s; running jobs are marked interrupted

secrets:
  bogie-token:
    file: "${BOGIE_TOKEN_FILE:-/dev/null}"

volumes:
  bogie-data:
