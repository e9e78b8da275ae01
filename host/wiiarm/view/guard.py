"""Who may talk to `wiiarm view`: its own page, and nothing else.

viser serves the page and its WebSocket on one port, both through the
`websockets` server: every request, the page's GET and the WebSocket
upgrade alike, passes `serve(process_request=...)`, and every message a page
sends arrives through the connection's `recv()`. `installed(gate)` puts the
gate in both places while viser builds its server (it calls
`websockets.asyncio.server.serve` then, from its own thread, while its
constructor waits) and reports whether it got there: a viser that serves
some other way is refused at start, never served unchecked.

The gate refuses, with 403 and a line on stderr:
  - a request whose Host is not a name this server listens on (a DNS
    rebinding page sends its own domain): 127.0.0.1, localhost, ::1, the
    --host address; listening on every interface (0.0.0.0, ::), also this
    machine's names and any IP address (an address is no rebinding);
  - a WebSocket whose Origin is not the page's own (a cross-site page);
  - off loopback, a request without the token printed in the URL (as
    Jupyter does): the page's GET carries it and gets it back as a
    cookie, which its WebSocket then carries.
The page itself may not be framed by another site (X-Frame-Options,
frame-ancestors): its own origin inside a frame would pass the checks.
Messages from a page are checked against viser's own message types before
viser sees them: a value that is not what the field holds (a string, a
list, null or NaN where a number goes; a slider outside its range; an
option a dropdown does not have) is refused with a line on stderr, never a
traceback. The page's share button (a public tunnel) and file uploads are
refused: the view offers neither. Who may drive is asked of `may_drive`
(driver.py) for every message that acts on the shared controls.
"""

import contextlib
import dataclasses
import hmac
import http
import ipaddress
import math
import secrets
import socket
import sys
import threading
import types
import typing
from http.cookies import CookieError, SimpleCookie
from urllib.parse import parse_qs, urlsplit

LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")
WILDCARD = ("", "0.0.0.0", "::")
TOKEN_PARAM = "token"
# Messages a page may never send to this view.
NEVER = frozenset({"ShareUrlRequest", "ShareUrlDisconnect", "FileTransferStartUpload", "FileTransferPart"})
# Messages that act on what every page shares (the controls, the scene): the driver's only.
DRIVING = frozenset({"GuiUpdateMessage", "GuiButtonHoldMessage", "CommandTriggerMessage", "GuiFormSubmitMessage",
                     "GuiFormDirtyMessage", "TransformControlsUpdateMessage", "TransformControlsDragStartMessage",
                     "TransformControlsDragEndMessage", "SceneNodeDragMessage", "SceneNodeClickMessage",
                     "ScenePointerMessage"})
MAX_SAID = 200          # lines on stderr about refusals; then one line saying the rest are not shown
KEEPALIVE_S = (2.0, 6.0)   # ping every 2 s, a page silent 6 s more is gone (its controls let go)

_PATCH_LOCK = threading.Lock()


class Refused(ValueError):
    """A page message that is not what viser's message type holds."""


def is_loopback(host):
    if host in ("localhost",):
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def url_host(host):
    """A host as a URL writes it: an IPv6 address in brackets."""
    return f"[{host}]" if ":" in host else host


def _split_host_header(value):
    """("name", port or None) of a Host header or an Origin's netloc; ValueError if malformed."""
    value = value.strip().lower()
    if value.startswith("["):
        name, sep, rest = value[1:].partition("]")
        if not sep or (rest and not rest.startswith(":")):
            raise ValueError(value)
        port = rest[1:] or None
    else:
        name, _, port = value.partition(":") if value.count(":") == 1 else (value, "", "")
        port = port or None
    if port is not None and not (port.isdigit() and 0 < int(port) < 65536):
        raise ValueError(value)
    name = name.rstrip(".")
    if not name:
        raise ValueError(value)
    return name, int(port) if port else None


class Gate:
    """The checks of one view server. host: the --host address; say_err:
    where a refusal is said (stderr)."""

    def __init__(self, host, say_err=None):
        self.host = host
        self.wildcard = host in WILDCARD
        self.loopback = is_loopback(host)
        self.token = None if self.loopback else secrets.token_urlsafe(24)
        names = set(LOOPBACK_NAMES)
        if not self.wildcard:
            names.add(host.lower().rstrip("."))
        else:
            for name in (socket.gethostname(), socket.getfqdn()):
                if name:
                    names.add(name.lower().rstrip("."))
        self.names = frozenset(names)
        self.port = None                  # once bound (set_port)
        self.may_drive = lambda connection, message: True
        self.handle_for = lambda connection, uuid: None
        self.on_refused_input = lambda connection, message: None
        self._say_err = say_err or (lambda text: print(text, file=sys.stderr, flush=True))
        self._said = 0
        self._lock = threading.Lock()
        self.refusals = 0

    # --- what is said ----------------------------------------------------------

    def say(self, text):
        with self._lock:
            self.refusals += 1
            self._said += 1
            said = self._said
        if said <= MAX_SAID:
            self._say_err(f"wiiarm view: {text}")
        elif said == MAX_SAID + 1:
            self._say_err(f"wiiarm view: more than {MAX_SAID} refusals: the rest are not shown")

    @property
    def cookie_name(self):
        return f"wiiarm-view-{self.port}"

    def set_port(self, port):
        self.port = port

    # --- requests (the page's GET, the WebSocket upgrade) -------------------------

    def _host_allowed(self, name, port):
        if port is not None and self.port is not None and port != self.port:
            return False
        if name in self.names:
            return True
        if self.wildcard:
            with contextlib.suppress(ValueError):
                ipaddress.ip_address(name)
                return True
        return False

    def check(self, headers, path):
        """None if the request may pass, else why not (one line)."""
        host = headers.get("Host")
        if host is None:
            return "no Host header"
        try:
            name, port = _split_host_header(host)
        except ValueError:
            return f"Host {host!r} is malformed"
        if not self._host_allowed(name, port):
            return f"Host {host!r} is not a name this view listens on (a DNS rebinding page?)"
        if headers.get("Upgrade", "").lower() == "websocket":
            origin = headers.get("Origin")
            if origin is None:
                return "a WebSocket without an Origin (not the view's page)"
            parts = urlsplit(origin)
            try:
                o_name, o_port = _split_host_header(parts.netloc)
            except ValueError:
                return f"Origin {origin!r} is not the view's page"
            # The view serves plain http: its page's origin is http://<its Host>.
            if parts.scheme != "http" or (o_name, o_port or 80) != (name, port or 80):
                return f"a WebSocket from {origin!r}: not the view's own page (a cross-site page?)"
        if self.token is not None and not self._token_in(headers, path):
            return "no valid token (open the URL wiiarm view printed, with its ?token=)"
        return None

    def _token_in(self, headers, path):
        return self._query_token(path) or self._cookie_token(headers)

    def _query_token(self, path):
        given = parse_qs(urlsplit(path).query).get(TOKEN_PARAM, [""])[0]
        return bool(given) and hmac.compare_digest(given.encode(), self.token.encode())

    def _cookie_token(self, headers):
        for value in headers.get_all("Cookie"):
            try:
                jar = SimpleCookie(value)
            except CookieError:
                continue
            morsel = jar.get(self.cookie_name)
            if morsel is not None and hmac.compare_digest(morsel.value.encode(), self.token.encode()):
                return True
        return False

    def wrap_process_request(self, inner):
        def process_request(connection, request):
            why = self.check(request.headers, request.path)
            if why is not None:
                self.say(f"refused {request.path.partition('?')[0]!r} from {_peer(connection)}: {why}")
                return connection.respond(http.HTTPStatus.FORBIDDEN, f"wiiarm view: {why}\n")
            response = inner(connection, request) if inner is not None else None
            if response is not None:
                # Not inside another site's frame: its page could not script the
                # view, but could lay its own buttons over the view's (clickjacking).
                response.headers["X-Frame-Options"] = "DENY"
                response.headers["Content-Security-Policy"] = "frame-ancestors 'none'"
            if response is not None and self.token is not None and self._query_token(request.path):
                # The page's own requests after this one (its WebSocket) carry the token as a cookie.
                response.headers["Set-Cookie"] = (f"{self.cookie_name}={self.token}; Path=/; HttpOnly; "
                                                  "SameSite=Strict")
            return response
        return process_request

    # --- messages from a page --------------------------------------------------------

    def incoming(self, connection, raw):
        """True if viser may have this message; else it is dropped (and said, if bad)."""
        from viser import _messages
        def first(kind, fields):
            if kind in NEVER:
                raise Refused(f"{kind}: this view offers no share link and no uploads")
            if kind == "GuiUpdateMessage" and isinstance(fields.get("uuid"), str) \
                    and isinstance(fields.get("updates"), dict):   # by the control's own kind, named
                check_gui_update(fields, self.handle_for(connection, fields["uuid"]))
        try:
            kind, fields = check_message(raw, _messages.Message, first)
        except Refused as why:
            self.say(f"refused a message from the page at {_peer(connection)}: {why}")
            return False
        if kind in DRIVING and not self.may_drive(connection, fields):
            self.on_refused_input(connection, fields if kind == "GuiUpdateMessage" else None)
            return False
        return True

    def connection_class(self, base):
        gate = self

        class GuardedConnection(base):
            async def recv(self, *args, **kwargs):
                while True:
                    raw = await super().recv(*args, **kwargs)
                    if gate.incoming(self, raw):
                        return raw
        return GuardedConnection


def _peer(connection):
    try:
        host, port = connection.remote_address[:2]
        return f"{url_host(host)}:{port}"
    except (TypeError, ValueError, AttributeError, OSError):
        return "a client"


@contextlib.contextmanager
def installed(gate):
    """While viser builds its server: every `websockets` server started is
    checked by the gate. Yields a list that holds True once the gate is in."""
    import websockets.asyncio.server as ws_server
    hooked = []
    with _PATCH_LOCK:
        original = ws_server.serve

        def serve(*args, **kwargs):
            if kwargs.get("create_connection") is not None:
                raise RuntimeError("viser brings its own WebSocket connection class: the view's gate cannot go in")
            kwargs["process_request"] = gate.wrap_process_request(kwargs.get("process_request"))
            kwargs["create_connection"] = gate.connection_class(ws_server.ServerConnection)
            kwargs.setdefault("ping_interval", KEEPALIVE_S[0])
            kwargs.setdefault("ping_timeout", KEEPALIVE_S[1])
            hooked.append(True)
            return original(*args, **kwargs)

        ws_server.serve = serve
        try:
            yield hooked
        finally:
            ws_server.serve = original


# --- the message checks: by viser's own message types -------------------------------

def check_message(raw, message_class, first=None):
    """(type name, fields) of a page message that matches its viser message
    type field by field; Refused otherwise. first(kind, fields): a check of
    its own before the fields' types."""
    import msgspec
    if not isinstance(raw, bytes):
        raise Refused("a text frame (the page sends binary messages)")
    try:
        mapping = msgspec.msgpack.decode(raw)
    except (msgspec.DecodeError, ValueError, TypeError) as err:
        raise Refused(f"not a message ({err})") from None
    if not isinstance(mapping, dict) or not isinstance(mapping.get("type"), str):
        raise Refused("a message without a type")
    kind = mapping.pop("type")
    cls = message_class._subclass_from_type_string().get(kind)
    if cls is None:
        raise Refused(f"no message type {kind[:60]!r}")
    if first is not None:
        first(kind, mapping)
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for name in mapping:
        if name not in fields:
            raise Refused(f"{kind} has no field {str(name)[:40]!r}")
    for name, f in fields.items():
        if name not in mapping:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING and f.init:
                raise Refused(f"{kind} without its field {name!r}")
            continue
        _check_value(mapping[name], hints.get(name, typing.Any), f"{kind}.{name}")
    try:
        message_class.deserialize(raw)      # what viser will do with it
    except Exception as err:                # noqa: BLE001 -- whatever viser would have raised on its thread
        raise Refused(f"{kind}: {type(err).__name__}: {err}") from None
    return kind, mapping


def _number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check_value(value, annotation, where):
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if annotation is typing.Any:
        _check_finite(value, where)
    elif annotation is float:
        if not _number(value) or not math.isfinite(value):
            raise Refused(f"{where}: {_show(value)} is not a finite number")
    elif annotation is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise Refused(f"{where}: {_show(value)} is not an integer")
    elif annotation in (str, bool, bytes):
        if type(value) is not annotation:
            raise Refused(f"{where}: {_show(value)} is not a {annotation.__name__}")
    elif annotation is type(None):
        if value is not None:
            raise Refused(f"{where}: {_show(value)} is not null")
    elif origin in (typing.Union, types.UnionType):
        for arg in args:
            with contextlib.suppress(Refused):
                _check_value(value, arg, where)
                return
        raise Refused(f"{where}: {_show(value)} is none of what it may be")
    elif origin is typing.Literal:
        if not any(type(value) is type(a) and value == a for a in args):
            raise Refused(f"{where}: {_show(value)} is not one of {', '.join(map(repr, args))}")
    elif origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise Refused(f"{where}: {_show(value)} is not a list")
        if len(args) == 2 and args[1] is Ellipsis:
            for i, v in enumerate(value):
                _check_value(v, args[0], f"{where}[{i}]")
        elif args:
            if len(value) != len(args):
                raise Refused(f"{where}: {len(value)} values, not {len(args)}")
            for i, (v, a) in enumerate(zip(value, args)):
                _check_value(v, a, f"{where}[{i}]")
    elif origin is dict or annotation is dict:
        if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
            raise Refused(f"{where}: {_show(value)} is not a mapping by name")
        for k, v in value.items():
            _check_value(v, args[1] if len(args) == 2 else typing.Any, f"{where}.{k}")
    else:
        _check_finite(value, where)


def _check_finite(value, where):
    """No NaN or infinity anywhere in a value of a field we do not type."""
    if isinstance(value, float) and not math.isfinite(value):
        raise Refused(f"{where}: {value!r} is not a finite number")
    if isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _check_finite(v, f"{where}[{i}]")
    elif isinstance(value, dict):
        for k, v in value.items():
            _check_finite(v, f"{where}.{k}")


def _show(value):
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def check_gui_update(fields, handle):
    """A control's new value from the page: of the control's own kind (a
    number for a slider, within its range; an option of a dropdown; a bool
    for a checkbox), for a control the page has. Refused otherwise."""
    updates = fields["updates"]
    if handle is None:
        raise Refused(f"no control {str(fields['uuid'])[:40]!r}")
    label = getattr(handle, "label", None) or "a control"
    if set(updates) != {"value"}:
        raise Refused(f"{label!r}: a page sets only a control's value, not {', '.join(map(str, updates))}")
    value, current = updates["value"], handle.value
    if isinstance(current, bool):
        ok = isinstance(value, bool)
    elif isinstance(current, (int, float)):
        ok = _number(value) and math.isfinite(value)
        lo, hi = getattr(handle, "min", None), getattr(handle, "max", None)
        if ok and ((lo is not None and value < lo) or (hi is not None and value > hi)):
            raise Refused(f"{label!r}: {_show(value)} is outside {lo:g}..{hi:g}")
    elif isinstance(current, str):
        ok = isinstance(value, str)
        options = getattr(handle, "options", None)
        if ok and options is not None and value not in options:
            raise Refused(f"{label!r}: {_show(value)} is not one of its options")
    elif isinstance(current, tuple):
        ok = isinstance(value, (list, tuple)) and len(value) == len(current) and all(
            type(v) is type(c) or (_number(v) and _number(c) and math.isfinite(v)) for v, c in zip(value, current))
    else:
        ok = False
    if not ok:
        raise Refused(f"{label!r}: {_show(value)} is not a value it takes")
