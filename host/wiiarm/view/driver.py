"""One page drives, the others watch.

The controls of the view are shared by every page that has it open (viser's
server-wide GUI): two pages at once would fight over the twin or the board.
So the first page to connect drives; a page that connects while another
drives watches (its scene and status move, its controls do nothing) until
it presses "Take control" -- a button only the watchers see. A page that
closes, or loses its connection (viser pings it: guard.KEEPALIVE_S), lets go
of everything it held, and so does a page that control is taken from: a
tilt left on a slider, a stick pushed, a button held never drive on without
the page that held them.

DriverSeat is the rule (ids only, no viser); PageSeats puts it on a viser
server: each page's own line saying who drives, the button, and the gate's
questions (guard.Gate.may_drive, handle_for, on_refused_input).
"""

import threading
import time

from wiiarm.view.panels import in_order

DRIVING_TEXT = "**You drive** the arm from this page."
WATCHING_TEXT = "**Watching**: another page drives the arm. Its controls here do nothing until you take control."
FREE_TEXT = "**Nobody drives** the arm: the page that drove it closed."
TAKE_LABEL = "Take control"
NOTICE_EVERY_S = 3.0     # a watcher that keeps pressing is told again at most this often


class DriverSeat:
    """Who drives, by page id. let_go(): everything held is let go (called
    whenever the driver leaves or changes); changed(): pages to tell."""

    def __init__(self, let_go, changed=None):
        self._let_go = let_go
        self._changed = changed or (lambda: None)
        self._lock = threading.Lock()
        self.driver = None
        self.pages = []         # open pages, in the order they came

    def join(self, page):
        with self._lock:
            if page not in self.pages:
                self.pages.append(page)
            if self.driver is None and len(self.pages) == 1:
                self.driver = page
        self._changed()

    def leave(self, page):
        with self._lock:
            if page in self.pages:
                self.pages.remove(page)
            was = self.driver == page
            if was:
                self.driver = None
        if was:
            self._let_go()
        self._changed()

    def take(self, page):
        """This page drives from now on (what the one before held is let go)."""
        with self._lock:
            if page not in self.pages or self.driver == page:
                return False
            self.driver = page
        self._let_go()
        self._changed()
        return True

    def drives(self, page):
        with self._lock:
            return page is not None and page == self.driver


class PageSeats:
    """The seat on a viser server whose requests pass gate (guard.Gate)."""

    def __init__(self, server, gate, let_go):
        live = getattr(getattr(server, "_websock_server", None), "_live_connections", None)
        gui_map = getattr(server.gui, "_gui_input_handle_from_uuid", None)
        if not isinstance(live, dict) or not isinstance(gui_map, dict):
            raise RuntimeError("this viser keeps its connections some other way: the view cannot tell its pages apart")
        self.server = server
        self._live = live
        self.seat = DriverSeat(let_go, self._show)
        self._lock = threading.Lock()
        self._pages = {}            # page id -> (client, status markdown, take button)
        self._take_uuids = {}       # take button uuid -> page id
        self._noticed = {}          # page id -> when a watcher was last told
        gate.may_drive = self.may_drive
        gate.handle_for = self.handle_for
        gate.on_refused_input = self.refused_input
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)

    # --- pages coming and going -----------------------------------------------------

    # Both on viser's event loop (async), so one page's coming and going
    # never swap: a page that closed before its connect callback ran is not
    # seated (a ghost holding the seat would leave nobody able to drive).
    async def _connect(self, client):
        if self._live.get(client.client_id) is None:
            return
        status = client.gui.add_markdown("", order=-1000.0)
        take = client.gui.add_button(TAKE_LABEL, color="orange", order=-999.0, visible=False,
                                     hint="drive the arm from this page (the page driving now then watches)")
        take.on_click(in_order(lambda event, page=client.client_id: self.seat.take(page)))
        with self._lock:
            self._pages[client.client_id] = (client, status, take)
            self._take_uuids[take._impl.uuid] = client.client_id
        self.seat.join(client.client_id)

    async def _disconnect(self, client):
        with self._lock:
            entry = self._pages.pop(client.client_id, None)
            if entry is not None:
                self._take_uuids.pop(entry[2]._impl.uuid, None)
            self._noticed.pop(client.client_id, None)
        self.seat.leave(client.client_id)

    def _show(self):
        with self._lock:
            pages = list(self._pages.items())
        driver = self.seat.driver
        for page, (_, status, take) in pages:
            status.content = (DRIVING_TEXT if page == driver else FREE_TEXT if driver is None else WATCHING_TEXT)
            take.visible = page != driver

    # --- the gate's questions -------------------------------------------------------------

    def page_of(self, connection):
        for page, conn in list(self._live.items()):
            if conn is connection:
                return page
        return None

    def may_drive(self, connection, fields):
        if fields.get("uuid") in self._take_uuids:      # a watcher's own way to drive
            return True
        return self.seat.drives(self.page_of(connection))

    def handle_for(self, connection, uuid):
        handle = self.server.gui._gui_input_handle_from_uuid.get(uuid)
        if handle is not None:
            return handle
        with self._lock:
            entry = self._pages.get(self.page_of(connection))
        if entry is None:
            return None
        return getattr(entry[0].gui, "_gui_input_handle_from_uuid", {}).get(uuid)

    def refused_input(self, connection, fields):
        """A watcher pressed or moved something: its page shows the shared
        value again, and it is told (not on every message) how to drive."""
        page = self.page_of(connection)
        with self._lock:
            entry = self._pages.get(page)
        if entry is None:
            return
        client = entry[0]
        if fields is not None:
            handle = self.server.gui._gui_input_handle_from_uuid.get(fields.get("uuid"))
            if handle is not None and not isinstance(handle.value, bool):
                from viser import _messages
                client._websock_connection.queue_message(
                    _messages.GuiUpdateMessage(handle._impl.uuid, {"value": handle.value}))
        now = time.monotonic()
        with self._lock:
            if now - self._noticed.get(page, -NOTICE_EVERY_S) < NOTICE_EVERY_S:
                return
            self._noticed[page] = now
        client.add_notification("Watching", f"Another page drives the arm: press “{TAKE_LABEL}” to drive from here.",
                                auto_close_seconds=4.0, color="orange")
