"""The README's controls tables (one per input device) and LED table are the
input library's own tables (printed by the twin), so the documentation
cannot drift from the firmware."""

import re
import subprocess

from wiiarm.paths import REPO
from wiiarm.twin import twin_binary


def test_readme_controls_match_the_firmware():
    printed = subprocess.run([str(twin_binary()), "--print-controls"], capture_output=True,
                             text=True, check=True).stdout.strip()
    readme = (REPO / "README.md").read_text()
    m = re.search(r"<!-- controls:.*?-->\n(.*?)\n<!-- end controls -->", readme, re.S)
    assert m, "README.md lost its controls markers"
    assert m.group(1).strip() == printed, "README controls table is stale: paste `program --print-controls`"
    # One table per input device, then the LEDs.
    for title in ("### Wii Remote\n", "### Wii Remote + Nunchuk\n", "### Gamepad\n", "### LEDs\n"):
        assert title in printed, title


def test_controls_per_arm_say_what_the_arm_cannot_do():
    def table(arm):
        return subprocess.run([str(twin_binary()), "--print-controls", "--arm", arm], capture_output=True,
                              text=True, check=True).stdout
    kesla, lynx = table("kesla2024"), table("lynx6")
    # The crane has no wrist: no row offers orientation hold in the modes that would use it.
    assert "| 2 | - (no wrist: no orientation hold on this arm) |" in kesla
    assert "orientation hold on / off |" not in kesla.replace("joint_mode", "")
    assert "| 2 | orientation hold on / off | orientation hold on / off | joint_mode[3] + |" in lynx
    # The Lynx's waist sets the tool's yaw: the gamepad's yaw row says so.
    assert "tool yaw: left +" not in lynx and "the waist sets the tool's yaw" in lynx
    r = subprocess.run([str(twin_binary()), "--print-controls", "--arm", "nosuch"], capture_output=True, text=True)
    assert r.returncode == 2 and "--print-controls [--arm NAME]" in r.stderr
