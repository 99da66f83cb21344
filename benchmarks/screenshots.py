"""Make the pictures of docs/: HTML reports shot in headless Chromium, and a solve plot.

    python benchmarks/screenshots.py            # writes docs/*.png (and the pages in a tmp dir)
    python benchmarks/screenshots.py --keep DIR # also keeps the HTML pages in DIR

Needs Chromium (Debian: ``apt-get install -y chromium``), matplotlib for the solve
plot (``pip install 'ikcheck[plots]'``) and Pillow only to shrink the PNGs when it is
there. Every page is made by the ikcheck command printed before it, from the repository
root, so the pictures can be made again and compared.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--hide-scrollbars",
)


def _ikcheck(*args: str) -> None:
    print("$ ikcheck " + " ".join(args))
    done = subprocess.run([sys.executable, "-m", "ikcheck", *args], cwd=ROOT, capture_output=True)
    if done.returncode not in (0, 1):
        raise SystemExit(f"ikcheck {' '.join(args)} failed:\n{done.stderr.decode()}")


def _chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    raise SystemExit("no Chromium found: apt-get install -y chromium")


def shoot(page: Path, out: Path, width: int = 1280, height: int = 2000) -> None:
    """A screenshot of ``page`` (a local HTML file), ``width`` x ``height`` px, to ``out``."""
    with tempfile.TemporaryDirectory() as profile:
        cmd = [
            _chromium(),
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--screenshot={out}",
            f"--window-size={width},{height}",
            page.resolve().as_uri(),
        ]
        subprocess.run(cmd, check=True, capture_output=True, timeout=120)
    _shrink(out)
    print(f"  -> {out.relative_to(ROOT)} ({out.stat().st_size // 1024} KB)")


def _shrink(path: Path) -> None:
    """Fewer colours and a smaller file (screenshots of flat pages lose nothing visible)."""
    try:
        from PIL import Image
    except ImportError:
        return
    with Image.open(path) as im:
        small = im.convert("RGB").quantize(colors=96, method=Image.Quantize.MEDIANCUT)
    small.save(path, optimize=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", metavar="DIR", help="keep the HTML pages in DIR")
    args = parser.parse_args()
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="ikcheck-pages-"))
    work.mkdir(parents=True, exist_ok=True)
    DOCS.mkdir(exist_ok=True)

    report = work / "buggy_elbow_sign.html"
    _ikcheck("verify", "puma560", "--ik", "samples/buggy_elbow_sign.py", "--html", str(report))
    shoot(report, DOCS / "verify_report.png", height=2200)

    site = work / "grade"
    _ikcheck(
        "grade", "puma560", "samples", "--helper", "samples/puma560_ik.py", "--no-cache",
        "--html", str(site),
    )
    shoot(site / "index.html", DOCS / "grade_page.png", height=1050)

    plot = DOCS / "solve_plot.png"
    _ikcheck("solve", "puma560", "--xyz", "0.5", "-0.2", "0.3", "--rpy", "0", "90", "0",
             "--plot", str(plot))  # fmt: skip
    _shrink(plot)
    print(f"  -> {plot.relative_to(ROOT)} ({plot.stat().st_size // 1024} KB)")
    if not args.keep:
        shutil.rmtree(work)


if __name__ == "__main__":
    main()
