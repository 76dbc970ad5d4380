"""Reading the files a node or command is started with (pure Python): each fault is one
line naming the file and what is wrong, never a traceback.

:func:`read_text` and :func:`load_yaml` raise :class:`FileFault` (a ``ValueError``) for a
file that cannot be opened, is a directory, is not UTF-8 text or is not YAML; each
loader wraps it in its own error, which its node or command says in one line with exit
code 2.
"""
from __future__ import annotations

from pathlib import Path


class FileFault(ValueError):
    """A file that cannot be read as what it should be: the one-line reason."""


def read_text(path, what: str = "file") -> str:
    """The UTF-8 text of ``path`` (``what`` names it in a fault: 'grasp library')."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise FileFault(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise FileFault(f"{what} {path} is not UTF-8 text (byte 0x{data[exc.start]:02x} "
                        f"at line {line})") from None


def load_yaml(path, what: str = "file"):
    """The YAML document of ``path``, parsed safely."""
    import yaml
    text = read_text(path, what)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise FileFault(f"{what} {path} is not YAML: {yaml_problem(exc)}") from None


def yaml_problem(exc) -> str:
    """A YAML error in one line: its problem and where (PyYAML's own text spans 4-8
    lines)."""
    mark = getattr(exc, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    problem = getattr(exc, "problem", None) or " ".join(str(exc).split())
    return f"{problem}{where}"
