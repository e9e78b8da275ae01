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
