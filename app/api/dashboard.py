"""The dashboard: the static page and its scripts (``frontend/``), and Plotly.js's strict bundle
vendored in ``frontend/vendor/`` (no CDN: the dashboard works offline). The strict bundle's
WebGL traces need no ``new Function``, which the page's Content-Security-Policy refuses;
``scripts/vendor_plotly.py`` downloads it again and records its version and sha256."""

from __future__ import annotations

import json
from pathlib import Path

import fastapi_swagger
from fastapi import APIRouter, FastAPI, Request, Response
from fastapi.responses import FileResponse
from fastapi.staticfiles import StaticFiles

FRONTEND = Path(__file__).resolve().parents[2] / "frontend"
PLOTLY_JS = FRONTEND / "vendor" / "plotly-strict.min.js"
# Its validator: the sha256 that scripts/vendor_plotly.py recorded (a test checks the file's).
PLOTLY_ETAG = '"{}"'.format(
    json.loads((FRONTEND / "vendor" / "plotly-strict.json").read_text())["sha256"]
)
# Swagger UI 5 (it reads OpenAPI 3.1, as FastAPI writes it), shipped by fastapi-swagger.
SWAGGER_UI = Path(fastapi_swagger.__file__).parent / "resources"

router = APIRouter(include_in_schema=False)


@router.get("/")
def dashboard() -> FileResponse:
    return FileResponse(FRONTEND / "index.html", headers={"Cache-Control": "no-cache"})


@router.get("/vendor/plotly.min.js")
def plotly_js(request: Request) -> Response:
    # Revalidated at every load, sent again only when it changed: a browser never keeps an
    # older bundle than the service's (an older one's WebGL traces were refused by the CSP).
    headers = {"Cache-Control": "no-cache", "ETag": PLOTLY_ETAG}
    if request.headers.get("if-none-match") == PLOTLY_ETAG:
        return Response(status_code=304, headers=headers)
    return FileResponse(PLOTLY_JS, media_type="text/javascript", headers=headers)


def mount(app: FastAPI) -> None:
    """Serve the dashboard at ``/`` (its files under ``/ui``)."""
    app.include_router(router)
    app.mount("/ui", StaticFiles(directory=FRONTEND), name="ui")
    # The API's page (/docs) from the installed swagger-ui, not a CDN.
    app.mount("/vendor/swagger-ui", StaticFiles(directory=SWAGGER_UI), name="swagger-ui")
