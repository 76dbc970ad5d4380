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


#: What the node says of each status of a resumed Hold: (warning, line).
RESUME_LINES = {
    "confirmed": (False, "the hand confirms the resumed Hold: holding"),
    "dropped": (True, "the hand does not confirm the resumed Hold (no closing digit touches "
                      "the object within {loss_time:g} s): Neutral, no torque"),
    "released": (False, "the resumed Hold was left by the user"),
}


class GripKeeper:
    """A controller's grip in its resume file: the path claimed at start-up
    (:func:`claim`), the predecessor's grip resumed once at the first time on the clock,
    the controller's saved on every change of state and at its state rate (not before
    it has resumed, nor while a resumed Hold is unconfirmed: the saved grip stays the
    predecessor's), and what became of a resumed Hold said once per change."""

    def __init__(self, path: Path, timeout: float):
        self.path, self.timeout = path, timeout       # [s] of wall clock
        self.to_resume = timeout > 0
        self._status_said = None
        if self.to_resume:
            claim(path)

    def resume(self, controller, t: float, wall: float) -> tuple[bool, str] | None:
        """Once: the saved grip handed to ``controller`` at ``t`` [s] of its clock;
        (a warning, the line to say), None without a file."""
        self.to_resume = False
        try:
            snap = load(self.path)
        except ResumeFileError as exc:
            return True, f"resume file ignored, starting in Neutral: {exc}"
        if snap is None:
            return None
        return False, f"{controller.resume(snap, t, wall, self.timeout)} ({self.path})"

    def save(self, controller, t: float, wall: float) -> str | None:
        """Save what ``controller`` holds at ``t``, when it is due; why it could not, or
        None."""
        if self.timeout <= 0 or t <= 0.0 or self.to_resume \
                or controller.resume_status == "pending":
            return None
        try:
            save(self.path, controller.snapshot(t, wall))
        except OSError as exc:
            return f"cannot save the grip to {self.path}: {exc}"
        return None

    def status_line(self, status, loss_time: float) -> tuple[bool, str | None] | None:
        """When a resumed Hold's ``status`` changed: (a warning, the line to say, None
        for a status not said); None when it did not change."""
        if status == self._status_said:
            return None
        self._status_said = status
        warning, line = RESUME_LINES.get(status, (False, None))
        return warning, line.format(loss_time=loss_time) if line else None
