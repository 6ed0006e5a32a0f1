# docker compose up: the dashboard on http://localhost:8000, jobs in the volume bogie-data.
# With a Dask cluster: docker compose -f compose.yaml -f compose.dask.yaml up --scale worker=4
services:
  bogie-lab:
    build: .
    image: bogie-lab
    ports:
      - "8000:8000"
    environment:
      BOGIE_WORKERS: "${BOGIE_WORKERS:-2}"
      BOGIE_TOKEN: "${BOGIE_TOKEN:-}"
      BOGIE_OPEN_READS: "${BOGIE_OPEN_READS:-true}"
    volumes:
      - bogie-data:/data
    restart: unless-stopped
    stop_grace_period: 20s  # streams close after 3 s; running jobs are marked interrupted

volumes:
  bogie-data:
