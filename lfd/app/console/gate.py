"""The operator console's door: a one-time token in front of viser's web server, as Jupyter has.

viser serves its page and its WebSocket from one ``websockets`` server and offers no hook to
refuse a request. :func:`gated_viser_server` starts a :class:`viser.ViserServer` whose request
handler is wrapped, for that one server's start, by a :class:`TokenGate`:

- a page request must carry ``?token=<token>`` (the URL the terminal prints); its answer sets a
  cookie with the token, ``HttpOnly`` and ``SameSite=Strict``, so the page's own requests and
  its WebSocket (which carry no query) get in;
- any other request needs that cookie; a browser's WebSocket also needs an ``Origin`` naming the
  host and port it connects to (the console's own page): another page, even one served by this
  machine on another port, which the browser would give the cookie, cannot drive the console;
- everything else is refused with ``403`` and a page that says what to open.

If the wrapping cannot be put in place (a viser release that starts its server differently),
the server is stopped and an error is raised: the console is never served without its token.
"""

from __future__ import annotations

import hmac
import http
import secrets
import threading
from collections.abc import Callable
from http.cookies import SimpleCookie
from types import SimpleNamespace
from typing import Any
from urllib.parse import parse_qs, urlsplit

from lfd.errors import StageUnavailableError

__all__ = ["COOKIE", "REFUSED", "TokenGate", "gated_viser_server", "new_token"]

COOKIE = "lfd_console_token"
REFUSED = (
    "lfd console: refused, this request carries no valid console token. "
    "Expected the URL exactly as the terminal printed it (console: http://<host>:<port>/?token=<token>); "
    "the token changes with every run."
)
_START_LOCK = threading.Lock()  # one gated start at a time: the wrapping is swapped in for its duration


def new_token() -> str:
    """A fresh, unguessable token (32 random bytes, URL-safe)."""
    return secrets.token_urlsafe(32)


class TokenGate:
    """Decides, request by request, whether it carries the console's token.

    Parameters
    ----------
    token : str
        The one token of this console.
    """

    def __init__(self, token: str) -> None:
        self.token = token
        self.port: int | None = None  # set once the server is bound
        self.refused = 0  # requests turned away, for the record

    def _same(self, candidate: str | None) -> bool:
        return candidate is not None and hmac.compare_digest(candidate.encode(), self.token.encode())

    def _from_query(self, path: str) -> str | None:
        values = parse_qs(urlsplit(path).query).get("token")
        return values[0] if values else None

    def _from_cookie(self, headers: Any) -> str | None:
        cookie = SimpleCookie()
        for raw in headers.get_all("Cookie") if hasattr(headers, "get_all") else [headers.get("Cookie", "")]:
            try:
                cookie.load(raw)
            except Exception:  # a malformed cookie header: no token in it
                continue
        return cookie[COOKIE].value if COOKIE in cookie else None

    def _origin_ok(self, headers: Any) -> bool:
        """A browser's WebSocket must come from the console's own page: its ``Origin`` names the ``Host`` it asks."""
        origin = headers.get("Origin")
        if origin is None:  # not a browser: the cookie is the check
            return True
        return urlsplit(origin).netloc.lower() == str(headers.get("Host", "")).lower()

    def wrap(self, serve_page: Callable[..., Any] | None) -> Callable[..., Any]:
        """``serve_page`` (viser's ``process_request``) behind the token check."""
        from websockets.datastructures import Headers
        from websockets.http11 import Response

        def refuse() -> Any:
            self.refused += 1
            body = REFUSED.encode()
            headers = Headers({"Content-Type": "text/plain; charset=utf-8", "Content-Length": str(len(body))})
            return Response(http.HTTPStatus.FORBIDDEN, "Forbidden", headers, body)

        def gated(connection: Any, request: Any) -> Any:
            upgrade = request.headers.get("Upgrade", "").lower() == "websocket"
            by_query = self._same(self._from_query(request.path))
            by_cookie = self._same(self._from_cookie(request.headers))
            if upgrade:
                return None if (by_cookie or by_query) and self._origin_ok(request.headers) else refuse()
            if not (by_query or by_cookie):
                return refuse()
            response = serve_page(connection, request) if serve_page is not None else None
            if response is not None and by_query:
                response.headers["Set-Cookie"] = f"{COOKIE}={self.token}; Path=/; HttpOnly; SameSite=Strict"
                response.headers["Cache-Control"] = "no-store"
            return response

        return gated


def gated_viser_server(host: str, port: int, gate: TokenGate) -> Any:
    """A started :class:`viser.ViserServer` on ``host:port`` (0: a free port) whose every request passes ``gate``."""
    import viser
    import websockets
    from viser.infra import _infra

    wrapped: list[bool] = []

    def serve(handler: Any, *args: Any, process_request: Any = None, **kwargs: Any) -> Any:
        wrapped.append(True)
        return websockets.asyncio.server.serve(handler, *args, process_request=gate.wrap(process_request), **kwargs)

    # viser's server module names the websockets package once; for this start it sees one whose serve() is gated.
    shim = SimpleNamespace(
        asyncio=SimpleNamespace(server=SimpleNamespace(serve=serve, ServerConnection=object)),
        exceptions=websockets.exceptions,
        datastructures=websockets.datastructures,
    )
    with _START_LOCK:
        real = _infra.websockets
        setattr(_infra, "websockets", shim)  # noqa: B010 (a module attribute swapped, for mypy too)
        try:
            server = viser.ViserServer(host=host, port=port, verbose=False)
        finally:
            setattr(_infra, "websockets", real)  # noqa: B010
    if not wrapped:
        server.stop()
        raise StageUnavailableError(
            f"confirm=console could not put its token check in front of viser {viser.__version__}'s web server "
            "(that release starts its server differently), so the console was not served. Expected viser 1.1; "
            "install it with pip install 'lfd[console]', or decide on the terminal with confirm=ask."
        )
    gate.port = int(server.get_port())
    return server
