"""Reading input files safely: YAML mappings and numeric CSV tables.

Every failure raises :class:`InputFileError` whose text names the file and says
what is wrong and what is allowed: a file that is not UTF-8 text, YAML whose
anchors and aliases expand to more than ``MAX_VALUES`` values (an alias bomb
expands to gigabytes; anchors, aliases and merge keys that share blocks are
fine), repeats a key (the last one would silently win), nests deeper than
``MAX_DEPTH``; a CSV without
the expected columns, with a non-numeric or non-finite value (with its line).
A 10^6-row CSV is read in about a second (numpy's parser; the slow row-by-row
scan only runs to locate an error).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import yaml

MAX_BYTES = 200 * 1024 * 1024  # no input file of shockopt is anywhere near this
MAX_DEPTH = 40  # problem files nest 3-4 levels
#: values a YAML file may hold once its aliases are expanded (the reference problem:
#: about 60; a 50-scenario file with shared blocks a few thousand)
MAX_VALUES = 100_000


class InputFileError(ValueError):
    """A file that cannot be read; ``str(err)`` names the file."""


def read_text(path: Path, what: str = "file") -> str:
    """The file as text: it must exist and be UTF-8 (a BOM is accepted)."""
    label = str(path)
    if not path.exists():
        raise InputFileError(f"{label}: {what} not found")
    if not path.is_file():
        raise InputFileError(f"{label}: {what} is not a regular file")
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise InputFileError(f"{label}: {what} is {size} bytes; at most {MAX_BYTES} allowed")
        data = path.read_bytes()
    except OSError as e:
        raise InputFileError(f"{label}: cannot read the {what}: {e.strerror}") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise InputFileError(
            f"{label}: not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start}); "
            "save the file as UTF-8"
        ) from None
    if "\x00" in text:
        raise InputFileError(f"{label}: contains NUL bytes: not a text file")
    return text


class _Refused(yaml.YAMLError):
    """Valid YAML that shockopt refuses to expand (its aliases would be too many values)."""


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader without duplicate keys, with a depth limit and a limit on the size
    its aliases expand to."""

    _depth = 0

    def get_single_node(self):
        node = super().get_single_node()
        if node is not None and _expanded_size(node, {}) > MAX_VALUES:
            raise _Refused(
                f"its anchors and aliases (&name, *name) expand to more than {MAX_VALUES} "
                "values (an alias bomb?); share fewer or smaller blocks"
            )
        return node

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            return super().compose_node(parent, index)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise yaml.MarkedYAMLError(
                    problem=f"nested more than {MAX_DEPTH} levels deep",
                    problem_mark=self.peek_event().start_mark,
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            self.flatten_mapping(node)  # merge keys (<<: *block) first, as SafeLoader does
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                raise yaml.MarkedYAMLError(
                    problem="a mapping key must be a plain value", problem_mark=key_node.start_mark
                ) from None
            if key in seen:
                raise yaml.MarkedYAMLError(
                    problem=f"duplicate key {key!r} (first at line {seen[key] + 1}); "
                    "give each key once",
                    problem_mark=key_node.start_mark,
                )
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


def _expanded_size(node, memo: dict) -> int:
    """Values under ``node`` with every alias expanded (memoized: the graph is shared)."""
    key = id(node)
    if key not in memo:
        memo[key] = MAX_VALUES + 1  # a cycle (a recursive alias) is too big
        if isinstance(node, yaml.MappingNode):
            pairs = node.value
            total = 1 + sum(_expanded_size(k, memo) + _expanded_size(v, memo) for k, v in pairs)
        elif isinstance(node, yaml.SequenceNode):
            total = 1 + sum(_expanded_size(v, memo) for v in node.value)
        else:
            total = 1
        memo[key] = min(total, MAX_VALUES + 1)
    return memo[key]


def read_yaml_mapping(path: Path, keys: str) -> dict:
    """The YAML file as a dict; InputFileError (file, line) if it cannot be one."""
    label = str(path)
    text = read_text(path, "file")
    try:
        raw = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 (a SafeLoader subclass)
    except _Refused as e:
        raise InputFileError(f"{label}: refused: {e}") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        raise InputFileError(
            f"{label}: not valid YAML{where}: {getattr(e, 'problem', e)}"
        ) from None
    except RecursionError:
        raise InputFileError(f"{label}: nested too deeply to be a shockopt file") from None
    if not isinstance(raw, dict):
        raise InputFileError(f"{label}: expected a mapping of keys ({keys})")
    return raw


def read_table(
    path: Path, columns: tuple[str, str], optional: tuple[str, ...] = ()
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """A CSV with a header naming ``columns`` (and maybe some of ``optional``).

    Returns the (rows, 2) array of ``columns`` and a dict of the optional columns
    given.  Every value must be a finite number; at least 2 data rows.
    """
    label = str(path)
    text = read_text(path, "CSV file")
    lines = text.splitlines()
    first = next((i for i, line in enumerate(lines) if line.strip()), None)
    want = ", ".join(columns) + (f" (optionally {', '.join(optional)})" if optional else "")
    if first is None:
        raise InputFileError(f"{label}: CSV file is empty; expected columns {want}")
    header = [c.strip() for c in lines[first].split(",")]
    unknown = [c for c in header if c not in columns and c not in optional]
    if unknown or any(c not in header for c in columns) or len(set(header)) != len(header):
        raise InputFileError(f"{label}: CSV file has columns {header}; expected {want}")
    body = "\n".join(lines[first + 1 :])
    try:
        with np.errstate(all="ignore"):
            data = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2, comments=None)
    except ValueError:
        raise InputFileError(_locate_bad_row(label, lines, first, len(header))) from None
    if data.shape[0] < 2:
        raise InputFileError(f"{label}: CSV file needs at least 2 data rows")
    if data.shape[1] != len(header):
        raise InputFileError(_locate_bad_row(label, lines, first, len(header)))
    if not np.all(np.isfinite(data)):
        row = int(np.flatnonzero(~np.all(np.isfinite(data), axis=1))[0])
        raise InputFileError(f"{label}: CSV row {row + 1}: every value must be a finite number")
    idx = [header.index(c) for c in columns]
    extra = {c: data[:, header.index(c)] for c in optional if c in header}
    return np.ascontiguousarray(data[:, idx]), extra


def _locate_bad_row(label, lines, first, width) -> str:
    for i, line in enumerate(lines[first + 1 :], start=first + 2):
        if not line.strip():
            continue
        cells = line.split(",")
        try:
            [float(c) for c in cells]
        except ValueError:
            shown = line if len(line) <= 60 else line[:57] + "..."
            return f"{label}: line {i}: non-numeric value in {shown!r}"
        if len(cells) != width:
            return f"{label}: line {i}: expected {width} values, got {len(cells)}"
    return f"{label}: the CSV file cannot be read as numbers"
