"""Where the package's files are: its installed share folder, else the source tree.

Pure Python (ament_index_python only, when it is there): nodes and commands resolve
their relative file parameters to read (model, grasp library, scenario, calibration
protocol) against :func:`config_dir`, and those to write (a bag, the URDF, the resume
file) inside the working folder (:func:`output_path`).
"""
from __future__ import annotations

from pathlib import Path

PACKAGE = "myo_hand"
SOURCE_ROOT = Path(__file__).resolve().parents[2]


def share_dir() -> Path | None:
    """The package's installed share folder (``share/myo_hand``), None without one."""
    try:
        from ament_index_python import get_package_share_directory
        return Path(get_package_share_directory(PACKAGE))
    except Exception:     # no ament index, or the package not installed in it
        return None


def _package_dir(name: str) -> Path:
    share = share_dir()
    if share is not None and (share / name).is_dir():
        return share / name
    return SOURCE_ROOT / name


def config_dir() -> Path:
    """The package's ``config/`` folder."""
    return _package_dir("config")


def msg_dir() -> Path:
    """The folder of the package's ``.msg`` files."""
    return _package_dir("msg")


def config_path(value: str, default_name: str) -> Path:
    """A file parameter's path: ``value`` as given when absolute, else relative to
    :func:`config_dir`; an empty ``value`` is ``default_name`` there."""
    path = Path(value or default_name)
    return path if path.is_absolute() else config_dir() / path


def output_path(value: str, parameter: str) -> Path:
    """Where a node writes what a parameter names: an absolute ``value`` as given (the
    user's choice); a relative one inside the working folder, which it may not leave
    (by ``..`` or a symlink out of it). Raises ``ParameterError`` naming ``parameter``."""
    from emg_hand_sim.common.params import ParameterError
    path = Path(value)
    if path.is_absolute():
        return path
    root = Path.cwd().resolve()
    inside = (root / path).resolve()
    if inside != root and root not in inside.parents:
        raise ParameterError(f"parameter '{parameter}' = '{value}' leads out of the working "
                             f"folder {root} (to {inside}); give an absolute path to write "
                             f"there")
    return root / path
