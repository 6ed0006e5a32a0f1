# docker compose up: the dashboard on http://127.0.0.1:8000, jobs in the volume bogie-data.
# With a Dask cluster: docker compose -f compose.yaml -f compose.dask.yaml up --scale worker=4
#
# The port is published on this machine's loopback address only; BOGIE_PUBLISH_HOST=0.0.0.0 (or
# another address) publishes it beyond, and then the service refuses to start without a token
# (BOGIE_TOKEN): the container listens on 0.0.0.0, and --published-host tells the server where
# it can really be reached. Change the address with the variable, not by editing the ports.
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
      BOGIE_TOKEN: "${BOGIE_TOKEN:-}"  # empty: no token, allowed only on loopback
    volumes:
      - bogie-data:/data
    restart: unless-stopped
    stop_grace_period: 20s  # streams close after 3 s; running jobs are marked interrupted

volumes:
  bogie-data:
