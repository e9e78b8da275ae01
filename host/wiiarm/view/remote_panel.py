"""The virtual remote in the page: tilt sliders, every button (held while
the mouse holds it), the connection, the Nunchuk stick where the firmware
takes one, and keyboard shortcuts (viser hotkeys: they also list in the
command palette, Ctrl+K).

Each button's label says what it does in the current mode, from the
firmware's own control table (wiiarm._native.controls(), button_map.h),
with the joint names of the arm for joint mode.
"""

import re

from wiiarm.protocol import MODE_NAMES
from wiiarm.view.remote import BUTTONS, EXTRA_KEYS, HOLD_HZ, KEY_TILT_DEG, TILT_KEYS, TILT_RANGE_DEG

SYMBOL = {"up": "▲ Up", "down": "▼ Down", "left": "◀ Left", "right": "▶ Right", "a": "A", "b": "B",
          "one": "1", "two": "2", "minus": "− Minus", "plus": "+ Plus", "home": "⌂ Home"}
COLOR = {"up": "gray", "down": "gray", "left": "gray", "right": "gray", "a": "teal", "b": "teal",
         "one": "cyan", "two": "cyan", "home": "red", "minus": "indigo", "plus": "indigo"}
# The control table's row for each button (first words of its "control" cell)
# and which half of a "x / y" cell it is.
ROW_OF = {"up": ("d-pad up", 0), "down": ("d-pad up", 1), "right": ("d-pad right", 0),
          "left": ("d-pad right", 1), "a": ("A", None), "b": ("B", None), "one": ("1", None),
          "two": ("2", None), "minus": ("-", None), "plus": ("+", None), "home": ("Home", None)}
MODES = MODE_NAMES    # the firmware's dictionary, in mode-number order

INTRO = """**Drive the arm.** Tilt the remote with the **pitch** and **roll** sliders
(or hold **I K J L**): the green target moves, the arm follows it. Hold **A** /
**B** to open / close the gripper, **−** changes mode, **+** goes home,
**Home** is the emergency hold.

Keys (held = held): **I K J L** tilt · **T G F H** d-pad · **O** A (open) ·
**C** B (close) · **1 2** · **M** − · **P** + · **X** Home · **Space** level.
All of them: Ctrl+K. The mouse and W A S D / arrows move the camera."""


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


def action_labels(rows, joint_names):
    """{mode: {button: what it does}} from the firmware's control rows;
    joint_names[k]: the joint joint_mode[k] drives."""
    out = {m: {} for m in MODES}
    for button, (start, half) in ROW_OF.items():
        row = next((r for r in rows if r[0] == start or r[0].startswith(start + " ")), None)
        for m, cell in zip(MODES, row[1:] if row else ("?",) * 3):
            text = _split(cell, half)
            text = re.sub(r"joint_mode\[(\d)\]",
                          lambda g: joint_names[int(g.group(1))] if int(g.group(1)) < len(joint_names)
                          else g.group(0), text)
            out[m][button] = "" if text.strip() in ("-", "") else text
    return out


def tilt_hints(rows, joint_names):
    hints = {}
    for axis, start in (("pitch", "tilt pitch"), ("roll", "tilt roll")):
        row = next((r for r in rows if r[0].startswith(start)), None)
        if row:
            cells = [re.sub(r"joint_mode\[(\d)\]", lambda g: joint_names[int(g.group(1))], c) for c in row[1:]]
            hints[axis] = f"{row[0]} — cartesian: {cells[0]}; spherical: {cells[1]}; joint: {cells[2]}"
    return hints


class RemotePanel:
    def __init__(self, server, remote, controls, info, stick_supported):
        gui = server.gui
        self.remote = remote
        names = [j["name"] for j in info["joints"]]
        joint_names = [names[k] if 0 <= k < len(names) else "?" for k in info["defaults"]["joint_mode"]]
        self.actions = action_labels(controls["buttons"], joint_names)
        hints = tilt_hints(controls["buttons"], joint_names)
        gui.add_markdown(INTRO)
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
            b = gui.add_button(self._label(name, "cartesian", key), color=COLOR.get(name),
                               hint=f"held while pressed; key {key}")
            # Async callbacks run in order on viser's event loop: a click (the
            # mouse let go) is never handled before the hold messages it ends.
            b.on_hold(self._holder(name), callback_hz=HOLD_HZ)
            b.on_click(self._letgo(name))
            self.buttons[name] = (b, key)
        self.mode = "cartesian"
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
            if stick_supported:
                plugged = gui.add_checkbox("Nunchuk plugged in", initial_value=False)
                sx = gui.add_slider("Stick x %", min=-100, max=100, step=1, initial_value=0)
                sy = gui.add_slider("Stick y %", min=-100, max=100, step=1, initial_value=0)
                center = gui.add_button("Center the stick")
                plugged.on_update(lambda e: setattr(remote, "nunchuk", plugged.value))
                sx.on_update(lambda e: setattr(remote, "stick", (sx.value / 100, remote.stick[1])))
                sy.on_update(lambda e: setattr(remote, "stick", (remote.stick[0], sy.value / 100)))

                def _center(_):
                    sx.value = sy.value = 0
                    remote.stick = (0.0, 0.0)
                center.on_click(_center)
                self.stick = (plugged, sx, sy)
            else:
                gui.add_markdown("This firmware build takes no Nunchuk yet: its stick appears here "
                                 "once the input sample carries it.")
                self.stick = None
        self._hotkeys(gui)

    def _label(self, name, mode, key):
        action = self.actions[mode].get(name) or "nothing in this mode"
        return f"{SYMBOL[name]} — {action}   [{key}]"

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

    def _hotkeys(self, gui):
        for name, key in BUTTONS:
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

    def show_mode(self, mode):
        """Relabels the buttons for `mode` (a mode name)."""
        if mode == self.mode or mode not in MODES:
            return
        self.mode = mode
        for name, (b, key) in self.buttons.items():
            b.label = self._label(name, mode, key)
