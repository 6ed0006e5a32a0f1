# bogie-lab: the dashboard and the jobs service, with the README's install steps.
FROM python:3.11-slim

WORKDIR /srv/bogie-lab
COPY pyproject.toml README.md ./
COPY bogie ./bogie
COPY app ./app
COPY frontend ./frontend
# The README's first command installs this way (here with the dask extra, for compose.dask.yaml).
RUN python3 -m venv .venv && .venv/bin/pip install -e '.[dask]'
# Compile the numba kernels now (some 16 s), so that a container starts warm.
RUN .venv/bin/bogie simulate --preset reference --speed 100 --t-end 1 > /dev/null

ENV BOGIE_DATABASE=/data/bogie-lab.sqlite
VOLUME /data
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s \
    CMD .venv/bin/python -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/v1/health')"
CMD [".venv/bin/bogie-lab", "serve", "--host", "0.0.0.0", "--port", "8000"]
