# bogie-lab: the dashboard and the jobs service, with the README's install steps.
FROM python:3.11-slim

# The service runs as an unprivileged user that owns only the job store and numba's cache; the
# code and the virtual environment stay root's, read-only to it.
RUN useradd --system --user-group --home-dir /nonexistent --no-create-home \
        --shell /usr/sbin/nologin bogie \
    && mkdir -p /data /var/cache/bogie-lab/numba \
    && chown bogie:bogie /data /var/cache/bogie-lab/numba

WORKDIR /srv/bogie-lab
COPY pyproject.toml README.md LICENSE requirements.lock ./
COPY bogie ./bogie
COPY app ./app
COPY frontend ./frontend
# The README's first command: every dependency at the version of requirements.lock (the dask
# extra's too, for compose.dask.yaml), then the project itself.
RUN python3 -m venv .venv && .venv/bin/pip install -r requirements.lock -e .
RUN .venv/bin/python -m compileall -q bogie app

# numba keeps its compiled kernels beside the sources unless told otherwise; those are not the
# user's to write, so they go to a directory it owns.
ENV NUMBA_CACHE_DIR=/var/cache/bogie-lab/numba \
    BOGIE_DATABASE=/data/bogie-lab.sqlite
USER bogie
# Compile the numba kernels now (some 15 s), as the user that runs them, so a container starts
# warm (else its workers compile them at start: the health check says "warming", jobs wait).
RUN .venv/bin/python -m bogie.studies.kernels

VOLUME /data
EXPOSE 8000
# The health route answers from the running application (not a static file); the start period
# covers the start (imports, the store opened and checked, interrupted jobs resumed).
HEALTHCHECK --start-period=60s --interval=30s --timeout=5s --retries=3 \
    CMD [".venv/bin/python", "-c", "import json, urllib.request; answer = urllib.request.urlopen('http://127.0.0.1:8000/api/v1/health', timeout=4); assert json.load(answer)['status'] == 'ok'"]
# A container listens on 0.0.0.0 to be reachable through a published port, so without a token
# (BOGIE_TOKEN or BOGIE_TOKEN_FILE) this refuses to start; compose.yaml publishes on 127.0.0.1
# and says so with --published-host 127.0.0.1 (see docs/service.md, "Deployment with compose").
CMD [".venv/bin/bogie-lab", "serve", "--host", "0.0.0.0", "--port", "8000"]
