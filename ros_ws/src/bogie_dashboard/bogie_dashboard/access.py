"""Who may open the dashboard: the bind policy and the access token.

Policy (issue 8): the dashboard listens on the loopback interface unless told otherwise;
listening on any other address (the train network) requires an access token, and then
every request must carry it. The token can come in three ways, so that a plain browser
works: ``?token=...`` in the URL (the server answers with a cookie and a redirect to the
same page without the token, so the token leaves the address bar and the page's own
requests carry the cookie), an ``Authorization: Bearer ...`` or ``X-Access-Token`` header
(scripts), or the cookie. Tokens are compared in constant time (``hmac.compare_digest``).

Without a token the server also refuses requests whose ``Host`` header is not a loopback
name, so a web page from elsewhere cannot read the dashboard through DNS rebinding.
"""
from __future__ import annotations

import hmac
import ipaddress
import re
import socket
from http.cookies import CookieError, SimpleCookie
from urllib.parse import parse_qs

#: The cookie that carries the token after a ``?token=`` visit.
COOKIE_NAME = "bogie_dashboard_token"
#: Shortest token accepted (characters): long enough not to be guessed over a network.
MIN_TOKEN_LENGTH = 16
# Characters that survive a URL query, a header and a cookie unchanged (the base64url alphabet and . ~).
_TOKEN_CHARS = re.compile(r"[A-Za-z0-9._~-]+")
_LOOPBACK_NAMES = {"localhost", "localhost.localdomain", "ip6-localhost"}


class DashboardConfigError(ValueError):
    """A dashboard setting (address, port, token, update rate) that cannot be used."""


def is_loopback(address: str) -> bool:
    """True for 127.0.0.0/8, ::1 and the name localhost."""
    address = address.strip().strip("[]")
    if address.lower() in _LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(address).is_loopback
    except ValueError:
        return False


def check_settings(address: str, port: int, token: str) -> None:
    """Raise :class:`DashboardConfigError` unless the settings are allowed by the policy."""
    if not isinstance(address, str) or not address.strip():
        raise DashboardConfigError("address: must be an IP address or host name, got an empty value")
    if not isinstance(port, int) or not 0 <= port <= 65535:
        raise DashboardConfigError(f"port: must be 0 (pick a free port) .. 65535, got {port!r}")
    if token:
        if len(token) < MIN_TOKEN_LENGTH or not _TOKEN_CHARS.fullmatch(token):
            raise DashboardConfigError(
                f"token: must be at least {MIN_TOKEN_LENGTH} characters of A-Z a-z 0-9 . _ ~ - "
                "(make one with: python3 -c 'import secrets; print(secrets.token_urlsafe(24))')")
    elif not is_loopback(address):
        raise DashboardConfigError(
            f"address: {address!r} is not a loopback address; serving the dashboard on another "
            "network requires an access token (set the parameter 'token' or 'token_file'), "
            "or keep the default address 127.0.0.1")


def _host_name(host_header: str) -> str:
    host = host_header.strip()
    if host.startswith("["):
        return host[1:host.find("]")] if "]" in host else host
    return host.rsplit(":", 1)[0] if host.count(":") == 1 else host


def authorize(token: str, path_query: str, headers) -> tuple[int, bool]:
    """Decide one request: ``(status, token_from_query)``.

    ``status`` is 200 (go on), 401 (no token given), or 403 (wrong token, or without a
    configured token a ``Host`` that is not loopback). ``token_from_query`` is True when the
    right token came as ``?token=`` (the caller then sets the cookie and redirects).
    ``headers`` is any mapping with ``.get`` (e.g. ``http.client.HTTPMessage``).
    """
    if not token:
        hosts = headers.get_all("Host") if hasattr(headers, "get_all") else [headers.get("Host")]
        hosts = [h for h in hosts or [] if h is not None]
        # No Host header (HTTP/1.0) is a local client; several are ambiguous: refused.
        allowed = len(hosts) <= 1 and all(is_loopback(_host_name(h)) for h in hosts)
        return (200 if allowed else 403), False
    candidates = []
    query_tokens = parse_qs(path_query).get("token", [])
    candidates += [(t, True) for t in query_tokens]
    auth = headers.get("Authorization", "")
    if auth[:7].lower() == "bearer ":
        candidates.append((auth[7:].strip(), False))
    if headers.get("X-Access-Token"):
        candidates.append((headers.get("X-Access-Token").strip(), False))
    cookie_header = headers.get("Cookie")
    if cookie_header:
        try:
            morsel = SimpleCookie(cookie_header).get(COOKIE_NAME)
        except CookieError:
            morsel = None
        if morsel is not None:
            candidates.append((morsel.value, False))
    if not candidates:
        return 401, False
    expected = token.encode()
    for given, from_query in candidates:
        if hmac.compare_digest(given.encode(), expected):
            return 200, from_query
    return 403, False


def public_url(address: str, port: int) -> str:
    """The URL to print: the bound address, or this machine's host name for a wildcard bind."""
    host = address.strip().strip("[]")
    if host in ("0.0.0.0", "::", ""):
        host = socket.gethostname()
    elif ":" in host:
        host = f"[{host}]"
    return f"http://{host}:{port}/"
