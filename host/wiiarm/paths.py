"""Where the host tools find their files: in the installed package (arm files
and the demo session ship as package data), or in the repository checkout
the package runs from (PYTHONPATH=host, an editable install), where arms/ and
firmware/ are the sources of truth.

    CHECKOUT       repository root, or None when running from an installed wheel
    REPO           the same (older name)
    ARMS_DIR       the checkout's arms/, else the packaged copy
    DATA_DIR       package data (demo session)
    GENERATED_DIR  the checkout's generated arm headers, else None
"""

from importlib import resources
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent


def _checkout():
    root = PACKAGE_DIR.parents[1]
    markers = (root / "firmware" / "lib", root / "arms", root / "host" / "CMakeLists.txt")
    return root if PACKAGE_DIR == root / "host" / "wiiarm" and all(m.exists() for m in markers) else None


def _package_path(*parts):
    # Wheels install unpacked, so the resource is a real directory.
    return Path(str(resources.files("wiiarm").joinpath(*parts)))


CHECKOUT = _checkout()
REPO = CHECKOUT
DATA_DIR = _package_path("data")
ARMS_DIR = CHECKOUT / "arms" if CHECKOUT else DATA_DIR / "arms"
GENERATED_DIR = (CHECKOUT / "firmware" / "lib" / "arms" / "src" / "wiiarm" / "generated"
                 if CHECKOUT else None)


def require_checkout(what: str) -> Path:
    """The checkout root, or a UserError saying `what` needs one."""
    if CHECKOUT is None:
        from wiiarm.cli import UserError
        raise UserError(f"{what} needs a checkout of the WiiArm repository (arms/ and firmware/); "
                        f"this wiiarm is installed at {PACKAGE_DIR}: run it from a clone "
                        "(PYTHONPATH=host python3 -m wiiarm ..., or pip install -e host)")
    return CHECKOUT
