"""Checking ``solver.ipopt`` options against IPOPT itself, when a file is read.

IPOPT knows its options and their allowed values; shockopt asks it instead of
keeping a copy of that list.  Each option is tried alone on a one-variable NLP;
IPOPT's own explanation (what is valid) goes into the message.  Its console
output is captured at the file-descriptor level (IPOPT prints from C).
"""

from __future__ import annotations

import os
import tempfile
from functools import lru_cache


def check_ipopt_options(options: dict) -> None:
    """ValueError '<option>: <why>' for the first option IPOPT rejects."""
    for key, value in options.items():
        why = _rejection(key, value if not isinstance(value, float) else float(value))
        if why:
            raise ValueError(f"{key}: {why}")


@lru_cache(maxsize=256)
def _rejection(key: str, value) -> str | None:
    import casadi as ca

    x = ca.SX.sym("x")
    opts = {"print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 3, "ipopt.print_level": 0}
    opts[f"ipopt.{key}"] = value
    with _captured_stdout() as out:
        try:
            solver = ca.nlpsol("option_check", "ipopt", {"x": x, "f": (x - 1) ** 2}, opts)
            solver(x0=0)
            status = solver.stats().get("return_status")
        except RuntimeError as e:
            status = str(e)
        text = out.read()
    if "No such IPOPT option" in status:
        return "not an IPOPT option (see the IPOPT options reference)"
    if "type mismatch" in status or "is_" in status:
        return f"wrong type of value {value!r} for this IPOPT option"
    if "Invalid options" in status or status == "Invalid_Option":
        return _explain(text) or f"IPOPT rejects the value {value!r}"
    return None


def _explain(text: str) -> str:
    """IPOPT's explanation, condensed to one line: the valid settings or range."""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    first = next((ln for ln in lines if ln.startswith("Setting:") or "not" in ln), "")
    allowed = []
    if "Valid Settings:" in lines:
        for ln in lines[lines.index("Valid Settings:") + 1 :]:
            if ln.startswith("Default:"):
                break
            allowed.append(ln.split(" ")[0])
    rng = next((ln for ln in lines if "<" in ln and "=" in ln), "")
    out = first.replace(" Check the option documentation.", "")
    if allowed:
        out += f" Allowed: {', '.join(allowed)}."
    elif rng:
        out += f" Allowed range: {rng}."
    return out.strip()


class _captured_stdout:
    """Capture what IPOPT prints for the block: CasADi passes it to Python's
    sys.stdout, plain C output goes to fd 1; both are caught."""

    def __enter__(self):
        import io
        import sys

        sys.stdout.flush()
        self._tmp = tempfile.TemporaryFile(mode="w+b")
        self._saved = os.dup(1)
        os.dup2(self._tmp.fileno(), 1)
        self._py, self._old = io.StringIO(), sys.stdout
        sys.stdout = self._py
        return self

    def read(self) -> str:
        import ctypes

        ctypes.CDLL(None).fflush(None)  # C stdio buffers, when fd 1 is not a tty
        self._tmp.seek(0)
        return self._py.getvalue() + self._tmp.read().decode("utf-8", "replace")

    def __exit__(self, *exc):
        import sys

        sys.stdout = self._old
        os.dup2(self._saved, 1)
        os.close(self._saved)
        self._tmp.close()
        return False
