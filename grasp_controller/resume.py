"""The controller's grip kept across a restart of its process (pure Python).

The controller writes what it holds (the grasp, each digit's springs' share and grip, the
time on its clock and on the wall clock) to a resume file on every change of state and at
its state rate. A controller that starts finds the file and, if its predecessor was
holding, resumes the Hold at no more than the saved torques, so that a restart neither
releases the object nor grips it harder. The hand must then confirm the grip (see
:meth:`grasp_controller.controller.GraspController.resume`).

The file is replaced atomically (a process killed while writing leaves the old one); one
that cannot be read is reported and ignored: the controller then starts in Neutral. A
path that holds anything but a resume file is refused at start-up (:func:`claim`): the
controller never overwrites a file it did not write.
"""
from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

from emg_hand_sim.hand.model import DIGITS

#: The file's format version.
FORMAT = 2


class ResumeFileError(Exception):
    """A resume file that cannot be read."""


@dataclass(frozen=True)
class Snapshot:
    """What a controller holds: its state's name, the grasp, per closing digit the
    springs' share and the grip [N m], the time [s] on its clock and on the wall clock,
    and the torque [N m] of the digits the grasp holds flexed."""

    state: str
    grasp: str
    spring: dict
    hold: dict
    clock_time: float
    wall_time: float
    flexed: float

    @property
    def holding(self) -> bool:
        """Whether the snapshot was taken holding an object (Hold or Squeeze)."""
        return self.state in ("Hold", "Squeeze")


def default_path(node_name: str, domain_id: str) -> Path:
    """The resume file of the controller node ``node_name`` (fully qualified) on the DDS
    domain ``domain_id``: under ``$ROS_HOME`` (default ``~/.ros``)/myo_hand/."""
    home = Path(os.environ.get("ROS_HOME") or Path.home() / ".ros")
    stem = node_name.strip("/").replace("/", "_") or "grasp_controller"
    return home / "myo_hand" / f"{stem}.domain{domain_id or 0}.resume.json"


def claim(path: Path) -> None:
    """Check that the controller may write ``path``: it does not exist, or it is a resume
    file (of any format version). Raises ResumeFileError for anything else (a directory,
    a file it did not write): the controller never destroys a file of someone else's."""
    if not os.path.lexists(path):
        return
    try:
        data = json.loads(path.read_bytes())
    except (OSError, ValueError) as exc:
        raise ResumeFileError(f"{path} exists and is not a resume file "
                              f"({getattr(exc, 'strerror', None) or exc}); not overwritten") \
            from None
    if not (isinstance(data, dict) and isinstance(data.get("format"), int)
            and {"state", "grasp"} <= set(data)):
        raise ResumeFileError(f"{path} exists and is not a resume file (JSON without a "
                              f"controller's state); not overwritten")


def save(path: Path, snapshot: Snapshot) -> None:
    """Write ``snapshot`` to ``path``, replacing the old file atomically: through a
    temporary file of a name of its own in the same folder, renamed over it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(json.dumps({"format": FORMAT, **asdict(snapshot)}))
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def load(path: Path) -> Snapshot | None:
    """The snapshot in ``path``; None when there is none. Raises ResumeFileError for a
    file that is not a snapshot (wrong format, unknown digits, torques not finite or
    negative)."""
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as exc:
        raise ResumeFileError(f"{path}: {exc}") from exc
    try:
        if data.pop("format") != FORMAT:
            raise ValueError("unknown format")
        snap = Snapshot(**data)
        _check(snap)
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ResumeFileError(f"{path}: not a resume file ({exc})") from exc
    return snap


def _check(snap: Snapshot) -> None:
    """Raise ValueError unless every field of ``snap`` has a usable value."""
    if not isinstance(snap.state, str) or not isinstance(snap.grasp, str):
        raise ValueError("state and grasp must be names")
    for field in (snap.spring, snap.hold):
        if set(field) - set(DIGITS):
            raise ValueError(f"unknown digits {sorted(set(field) - set(DIGITS))}")
        if not all(_usable_torque(v) for v in field.values()):
            raise ValueError("torques must be finite and not negative")
    if not all(math.isfinite(float(v)) for v in (snap.clock_time, snap.wall_time)):
        raise ValueError("times must be finite")
    if not _usable_torque(snap.flexed):
        raise ValueError("the flexed digits' torque must be finite and not negative")


def _usable_torque(value) -> bool:
    """Whether ``value`` is a torque a resumed controller may apply: a finite number >= 0."""
    return isinstance(value, (int, float)) and math.isfinite(value) and value >= 0
