"""report.pdf: the HTML report printed by headless Chromium (Debian's ``chromium``;
also ``chromium-browser`` or Google Chrome).  Where no such browser is installed the
design still completes, with the HTML only, and says so."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
TIMEOUT_S = 120


def browser() -> str | None:
    return next((b for b in map(shutil.which, BROWSERS) if b), None)


def headless(args: list[str], timeout: float = TIMEOUT_S) -> subprocess.CompletedProcess:
    """Run the browser headless with a throw-away profile (no network is needed: the
    page is a local file with its figures embedded)."""
    exe = browser()
    if exe is None:
        raise FileNotFoundError("no Chromium found (install Debian's chromium package)")
    with tempfile.TemporaryDirectory(prefix="shockopt-chromium-") as profile:
        cmd = [
            exe,
            "--headless",
            "--disable-gpu",
            "--no-sandbox",
            "--no-first-run",
            f"--user-data-dir={profile}",
            "--disable-extensions",
            *args,
        ]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def print_pdf(html: Path, pdf: Path) -> tuple[Path | None, str]:
    """(the PDF, "") or (None, why not)."""
    try:
        # one process (no zygote, no renderer processes): 1.0 s instead of 1.4 s a print
        # on a 2-core machine, the same pages and text
        run = headless(
            [
                "--single-process",
                "--no-zygote",
                "--no-pdf-header-footer",
                f"--print-to-pdf={pdf}",
                Path(html).resolve().as_uri(),
            ]
        )
    except FileNotFoundError as e:
        return None, str(e)
    except subprocess.TimeoutExpired:
        return None, f"Chromium did not print within {TIMEOUT_S} s"
    if not Path(pdf).is_file():
        return None, f"Chromium printed no PDF: {run.stderr.strip()[-300:]}"
    return Path(pdf), ""
