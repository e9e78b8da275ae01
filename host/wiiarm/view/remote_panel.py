"""The virtual remote in the page: tilt sliders, every button (held while
the mouse holds it), the connection, the Nunchuk (plugged in or not, its
stick and its C and Z buttons), and keyboard shortcuts (viser hotkeys: they
also list in the command palette, Ctrl+K).

Each button's label says what it does in the current mode with the device
connected now (the Wii Remote alone or with its Nunchuk), read from the
firmware's own controls table for that device (wiiarm._native.controls(),
firmware/lib/input), with the joint names of the arm for joint mode; a row
the arm cannot do (orientation hold without a wrist) says so.
"""

import re

from wiiarm import protocol
from wiiarm.view.remote import (BUTTONS, EXTRA_KEYS, HOLD_HZ, KEY_TILT_DEG, NUNCHUK, NUNCHUK_BUTTONS,
                                TILT_KEYS, TILT_RANGE_DEG, WII_REMOTE, device_table)

SYMBOL = {"up": "▲ Up", "down": "▼ Down", "left": "◀ Left", "right": "▶ Right", "a": "A", "b": "B",
          "one": "1", "two": "2", "minus": "− Minus", "plus": "+ Plus", "home": "⌂ Home",
          "c": "C", "z": "Z"}
COLOR = {"up": "gray", "down": "gray", "left": "gray", "right": "gray", "a": "teal", "b": "teal",
         "one": "cyan", "two": "cyan", "home": "red", "minus": "indigo", "plus": "indigo",
         "c": "grape", "z": "grape"}
# How the tables write a button that is not its own name.
SPELLED = {"-": "minus", "+": "plus", "1": "one", "2": "two"}
MODES = protocol.MODE_NAMES   # the firmware's names, in Mode order
NOT_ON_THIS_ARM = {"wrist": "nothing on this arm (no wrist: no orientation hold)",
                   "tool_yaw": "nothing on this arm (its waist sets the tool's yaw)"}

INTRO = """**Drive the arm.** Tilt the remote with the **pitch** and **roll** sliders
(or hold **I K J L**): the green target moves, the arm follows it. Hold **A** /
**B** to open / close the gripper, **−** changes mode, **+** goes home,
**Home** is the emergency hold, **2** holds the tool's orientation (LEDs and
the tool axis show it). Plug in the Nunchuk (below) for its stick and C / Z.

Keys (held = held): **I K J L** tilt · **T G F H** d-pad · **O** A (open) ·
**C** B (close) · **1 2** · **M** − · **P** + · **X** Home · **Y N** C / Z ·
**Space** level. All of them: Ctrl+K. The mouse and W A S D / arrows move the camera."""


def _split(cell, half):
    """One half of an "x: forward + / back -" cell; a bare sign borrows the
    words before the other half's sign ("wrist rotate + / -")."""
    if half is None:
        return cell
    parts = [p.strip() for p in cell.split(" / ")]
    if len(parts) != 2:
        return cell
    if parts[1] in ("+", "-", "−"):
        parts[1] = re.sub(r"\s*[+-]$", "", parts[0]) + " " + parts[1]
    return parts[half]


def parse_control(control, buttons):
    """(button names, condition) of a table row's control cell: "d-pad up /
    down, orientation hold on" -> (["up", "down"], "orientation hold on"),
    "A / B (hold)" -> (["a", "b"], ""). A row about anything but buttons of
    this device (tilt, a stick, a trigger, a button held with tilt) -> ([], ...)."""
    base = re.sub(r"\s*\([^)]*\)", "", control).strip()     # "(hold)", "(Xbox A, ...)"
    base, _, condition = base.partition(", ")
    if " + " in base:                                        # a combination: "1 (held) + tilt"
        return [], condition
    names, prefix = [], ""
    for i, part in enumerate(p.strip() for p in base.split(" / ")):
        if i == 0 and part.startswith("d-pad "):
            prefix, part = "d-pad ", part[len("d-pad "):]
        elif prefix and part.startswith(prefix):
            part = part[len(prefix):]
        name = SPELLED.get(part, part.lower())
        if name not in buttons:
            return [], condition
        names.append(name)
    return names, condition


def unmet(needs, needs_bits, hold_kind):
    """The first thing a row needs that the arm lacks (NOT_ON_THIS_ARM key) or None."""
    lacks = {"none": ("wrist", "tool_yaw"), "approach": ("tool_yaw",)}.get(hold_kind, ())
    for what in ("wrist", "tool_yaw"):
        if needs & needs_bits[what] and what in lacks:
            return what
    return None


def _joint_names(text, joint_names):
    return re.sub(r"joint_mode\[(\d)\]", lambda g: joint_names[int(g.group(1))]
                  if int(g.group(1)) < len(joint_names) else g.group(0), text)


def action_labels(device, joint_names, needs_bits=None, hold_kind="free"):
    """{mode: {button: what it does}} from a device's table (an entry of
    controls()["devices"]); joint_names[k]: the joint joint_mode[k] drives;
    hold_kind: what orientation hold does on the arm (controls()["orientation_hold"])."""
    out = {m: {b: [] for b in device["buttons"]} for m in MODES}
    for control, *cells, needs in device["rows"]:
        names, condition = parse_control(control, device["buttons"])
        lacking = unmet(needs, needs_bits, hold_kind) if needs_bits else None
        for half, button in enumerate(names):
            for m, cell in zip(MODES, cells):
                text = _split(cell, half if len(names) == 2 else None)
                if text.strip() in ("-", ""):
                    continue
                if lacking and m != "joint":
                    text = NOT_ON_THIS_ARM[lacking]
                elif condition:
                    text = f"{text} ({condition})"
                out[m][button].append(_joint_names(text, joint_names))
    return {m: {b: " · ".join(t) for b, t in labels.items()} for m, labels in out.items()}


def analog_hints(device, joint_names):
    """Hints of the sliders from the rows about tilt and the stick: {"pitch",
    "roll", "stick_x", "stick_y"} -> text (only those the device's table has)."""
    hints = {}
    for control, *cells, _ in device["rows"]:
        for key, start in (("pitch", "tilt pitch"), ("roll", "tilt roll"), ("stick_y", "stick up"),
                           ("stick_x", "stick left")):
            if control.startswith(start) and key not in hints:
                c = [_joint_names(cell, joint_names) for cell in cells]
                hints[key] = f"{control} — cartesian: {c[0]}; spherical: {c[1]}; joint: {c[2]}"
    return hints


class RemotePanel:
    def __init__(self, server, remote, controls, info):
        gui = server.gui
        self.remote = remote
        names = [j["name"] for j in info["joints"]]
        joint_names = [names[k] if 0 <= k < len(names) else "?" for k in info["defaults"]["joint_mode"]]
        hold_kind = controls["orientation_hold"].get(info["name"], "none")
        self.actions = {d: action_labels(device_table(controls, d), joint_names, controls["needs"], hold_kind)
                        for d in (WII_REMOTE, NUNCHUK)}
        self.hints = {d: analog_hints(device_table(controls, d), joint_names) for d in (WII_REMOTE, NUNCHUK)}
        gui.add_markdown(INTRO)
        hints = self.hints[WII_REMOTE]
        self.pitch = gui.add_slider("Pitch °", min=-TILT_RANGE_DEG, max=TILT_RANGE_DEG, step=1.0,
                                    initial_value=0.0, hint=hints.get("pitch"))
        self.roll = gui.add_slider("Roll °", min=-TILT_RANGE_DEG, max=TILT_RANGE_DEG, step=1.0,
                                   initial_value=0.0, hint=hints.get("roll"))

        @self.pitch.on_update
        def _(event):
            remote.set_tilt(pitch=self.pitch.value)

        @self.roll.on_update
        def _(event):
            remote.set_tilt(roll=self.roll.value)

        level = gui.add_button("Level the remote [Space]", color="gray")
        level.on_click(lambda _: self.level())
        self.buttons = {}
        for name, key in BUTTONS:
            self.buttons[name] = (self._button(gui, name, key), key)
        self.mode, self.device = "cartesian", WII_REMOTE
        with gui.add_folder("Connection", expand_by_default=False):
            connected = gui.add_checkbox("Remote connected", initial_value=remote.connected,
                                         hint="off: the remote is gone (the arm holds, LEDs dark)")
            silent = gui.add_checkbox("Out of range", initial_value=False,
                                      hint="connected but no reports: the firmware holds after in.timeout")
            accel = gui.add_checkbox("Accelerometer (A held at connection)", initial_value=remote.accel_mode,
                                     hint="off: buttons only, tilt does nothing (LED 3 dark)")
        connected.on_update(lambda e: setattr(remote, "connected", connected.value))
        silent.on_update(lambda e: setattr(remote, "silent", silent.value))
        accel.on_update(lambda e: setattr(remote, "accel_mode", accel.value))
        self.connected, self.silent, self.accel = connected, silent, accel
        with gui.add_folder("Nunchuk", expand_by_default=False):
            plugged = gui.add_checkbox("Nunchuk plugged in", initial_value=remote.nunchuk,
                                       hint="plugged in or out while connected: the arm neither stops nor moves")
            self.stick_x = gui.add_slider("Stick x %", min=-100, max=100, step=1, initial_value=0)
            self.stick_y = gui.add_slider("Stick y %", min=-100, max=100, step=1, initial_value=0)
            center = gui.add_button("Center the stick", color="gray")
            for name, key in NUNCHUK_BUTTONS:
                self.buttons[name] = (self._button(gui, name, key), key)
        plugged.on_update(lambda e: self.plug(plugged.value))
        self.stick_x.on_update(lambda e: remote.set_stick(x=self.stick_x.value / 100))
        self.stick_y.on_update(lambda e: remote.set_stick(y=self.stick_y.value / 100))
        center.on_click(lambda _: self.center_stick())
        self.plugged, self.center = plugged, center
        self._hotkeys(gui)
        self._relabel()

    def _button(self, gui, name, key):
        b = gui.add_button(self._label(name, "cartesian", WII_REMOTE, key), color=COLOR.get(name),
                           hint=f"held while pressed; key {key}")
        # Async callbacks run in order on viser's event loop: a click (the
        # mouse let go) is never handled before the hold messages it ends.
        b.on_hold(self._holder(name), callback_hz=HOLD_HZ)
        b.on_click(self._letgo(name))
        return b

    def _label(self, name, mode, device, key):
        labels = self.actions[device][mode]
        if name not in labels:
            return f"{SYMBOL[name]} — plug in the Nunchuk   [{key}]"
        return f"{SYMBOL[name]} — {labels[name] or 'nothing in this mode'}   [{key}]"

    def _holder(self, name):
        async def hold(event):
            self.remote.hold(name)
        return hold

    def _letgo(self, name):
        async def let_go(event):
            self.remote.let_go(name)
        return let_go

    def level(self):
        self.remote.level()
        self.pitch.value = 0.0
        self.roll.value = 0.0

    def plug(self, plugged):
        """The Nunchuk plugged in or out (out: its stick centred, the sliders too)."""
        self.remote.plug_nunchuk(plugged)
        if not plugged:
            self.stick_x.value = self.stick_y.value = 0
        self.show_mode(self.mode)

    def center_stick(self):
        self.remote.set_stick(0.0, 0.0)
        self.stick_x.value = self.stick_y.value = 0

    def _hotkeys(self, gui):
        for name, key in BUTTONS + NUNCHUK_BUTTONS:
            cmd = gui.add_command(f"Remote {SYMBOL[name]}", description="hold the key to hold the button",
                                  hotkey=key)
            cmd.on_trigger(lambda e, n=name, k=key: self.remote.key(k, n))
        for name, key in EXTRA_KEYS:
            cmd = gui.add_command(f"Remote {SYMBOL[name]} ({key} key)", hotkey=key)
            cmd.on_trigger(lambda e, n=name, k=key: self.remote.key(k, n))
        for key, axis, sign in TILT_KEYS:
            what = {("pitch", 1): "nose up", ("pitch", -1): "nose down", ("roll", 1): "roll left",
                    ("roll", -1): "roll right"}[(axis, sign)]
            cmd = gui.add_command(f"Tilt {what} {KEY_TILT_DEG:g}°", description="while the key is held",
                                  hotkey=key)
            cmd.on_trigger(lambda e, k=key, t=(axis, sign): self.remote.key(k, t))
        gui.add_command("Level the remote", hotkey="space").on_trigger(lambda e: self.level())

    def _relabel(self):
        device = self.device
        for name, (b, key) in self.buttons.items():
            b.label = self._label(name, self.mode, device, key)
        nunchuk = device == NUNCHUK
        for name, _ in NUNCHUK_BUTTONS:
            self.buttons[name][0].disabled = not nunchuk
        for handle in (self.stick_x, self.stick_y, self.center):
            handle.disabled = not nunchuk
        hints = self.hints[device]
        for key, handle in (("pitch", self.pitch), ("roll", self.roll), ("stick_x", self.stick_x),
                            ("stick_y", self.stick_y)):
            handle.hint = hints.get(key, "does nothing with this device")

    def show_mode(self, mode):
        """Relabels the controls for `mode` (a mode name) and the device connected now."""
        device = self.remote.device()
        if (mode, device) == (self.mode, self.device) or mode not in MODES:
            return
        self.mode, self.device = mode, device
        self._relabel()
