"""User files as text and YAML: one clear line for every way such a file can be unreadable.

Vessel, criteria and scatter files come from users: a directory given for a file, a binary file, a
file of gigabytes, YAML nested thousands of levels deep or with a key given twice must each give one
line that says what is wrong (issue 16), never a traceback, a silently kept last value or a
memory blow-up.  :func:`read_text` and :func:`load_yaml` raise :class:`UserFileError` (``where``,
``message``); each loader turns it into its own error type with the file's name.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

__all__ = ["UserFileError", "MAX_BYTES", "read_text", "load_yaml"]

MAX_BYTES = 64 * 1024 * 1024  # a vessel, criteria or scatter file of more is not one (the largest shipped: 30 kB)


class UserFileError(ValueError):
    """A user file cannot be read: ``where`` (line and column, or "(file)") and ``message``."""

    def __init__(self, where: str, message: str):
        self.where, self.message = where, message
        super().__init__(f"{where}: {message}")


class _UniqueKeyLoader(yaml.SafeLoader):
    """The safe loader, refusing a mapping key given twice (YAML would keep the last silently)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for key_node, _ in node.value:
                try:
                    key = self.construct_object(key_node, deep=True)
                    hash(key)
                except TypeError:
                    continue  # an unhashable key: the base class reports it
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {key!r} (first given on line {seen[key] + 1})",
                        key_node.start_mark)
                seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _UniqueKeyLoader.construct_mapping)


def read_text(path) -> str:
    """The UTF-8 text of a user file.

    Raises
    ------
    UserFileError
        A directory, a missing or unreadable file, one larger than :data:`MAX_BYTES`, or not UTF-8.
    """
    p = Path(path)
    if p.is_dir():
        raise UserFileError("(file)", "is a directory, not a file: give the YAML file itself")
    try:
        size = p.stat().st_size
        if size > MAX_BYTES:
            raise UserFileError("(file)", f"is {size / 2**20:.0f} MiB: too large for this kind of file "
                                          f"(at most {MAX_BYTES // 2**20} MiB)")
        data = p.read_bytes()
    except OSError as exc:
        raise UserFileError("(file)", f"cannot be read ({exc.strerror or exc})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise UserFileError(f"line {line}", f"is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                                            f"{exc.start}): a binary file? save it as UTF-8 YAML") from None


def load_yaml(text: str) -> Any:
    """The YAML document of ``text`` (safe loader, duplicate keys refused).

    Raises
    ------
    UserFileError
        Invalid YAML (with line and column), a duplicate key, or nesting too deep to read.
    """
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)
    except RecursionError:
        raise UserFileError("(file)", "is nested too deeply to read (thousands of levels of [ or {): not a "
                                      "file of this kind") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "(file)"
        raise UserFileError(where, f"is not valid YAML: {getattr(exc, 'problem', None) or exc}") from None
