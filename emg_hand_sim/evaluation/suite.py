"""A suite of trials from a suite file (``config/eval_*.yaml``; pure Python).

A suite names its factors, each a list of values or a range, and how to combine them::

    name: grasps
    design: grid            # every combination; or random: `trials` draws
    trials: 40              # (random only)
    repetitions: 1          # each combination this many times, with its own seed
    seed: 0                 # the base seed
    factors:
      grasp: [lateral, tripod]
      object: [small_box, sphere]
      level: {range: [0.4, 0.8], steps: 3}     # steps for a grid; drawn for random
    objects:                # the objects the suite names
      small_box: {shape: box, size: [0.02, 0.025, 0.015], mass: 0.05}
    objects_for:            # instead of an `object` factor: the objects each grasp suits
      lateral: [small_box]
    timing: {hold: 1.0}     # the task's phases [s] other than the defaults (TrialTiming)
    task: grasp             # the task (task_spec.TASKS): grasp (the default), pick_and_place
    approaches:             # pick_and_place: how the hand takes each grasp's objects
      power: {roll: 90, pitch: 0, at: [0.095, 0.0, 0.026]}     # (task_spec.Approach)
      power:bar: {roll: 90, at: [0.095, 0.0, 0.024]}           # that grasp on that object

A suite of several tasks lists its ``parts`` instead, each a suite of one task as above;
``name``, ``design``, ``trials``, ``repetitions``, ``seed`` and ``timing`` given at the top
are every part's unless the part gives its own::

    name: tasks
    parts:
      - {task: pick_and_place, factors: {...}, objects: {...}, objects_for: {...}}
      - {task: box_and_blocks, factors: {...}}

Every factor is one of :data:`FACTORS`. The trials are numbered through the parts in
order; a trial's seed is the base seed plus its number, so that each trial reproduces on
its own.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import replace
from pathlib import Path
from typing import NamedTuple

import numpy as np

from emg_classifier.model import ClassifierModel, ModelFileError
from emg_hand_sim.common.files import FileFault, load_yaml
from emg_hand_sim.common.paths import config_path
from emg_hand_sim.evaluation.factors import VECTORS, check_factor, check_object
from emg_hand_sim.evaluation.task_spec import TASKS, Approach, PickAndPlace
from emg_hand_sim.evaluation.trial import DISTURBANCES, TrialSpec, TrialTiming
from emg_hand_sim.simulator.scene import ObjectSpec
from grasp_controller.grasps import load_grasps

#: factor -> what it sets: the trial's field, or (the config, its field)
FACTORS = {
    "grasp": "grasp", "object": "obj", "mass": ("obj", "mass"),
    "pose_offset": "pose_offset", "level": "level",
    "disturbance": "disturbance", "pull": "pull", "model_file": "model_file",
    "subject_seed": ("forearm", "subject_seed"), "session_seed": ("forearm", "session_seed"),
    "electrode_shift_deg": ("forearm", "electrode_shift_deg"),
    "amplifier_noise": ("forearm", "amplifier_noise"),
    "hand_length": ("sim", "hand_length"), "hand_breadth": ("sim", "hand_breadth"),
    "moment_arm_scale": ("sim", "tendon", "moment_arm"),
    "stiffness_scale": ("sim", "tendon", "stiffness"),
    "friction_scale": ("sim", "tendon", "friction"),
    "contact_normal": ("sim", "contact_normal"),
    "contact_stiffness": ("sim", "contact", "stiffness"),
    "contact_damping": ("sim", "contact", "damping"),
    "max_torque": ("controller", "max_torque"),
    "closing_speed": ("controller", "closing_speed"),
    "flexed_torque": ("controller", "flexed_torque"),
    "flexing_rate": ("controller", "flexing_rate"),
    "slip_gain": ("controller", "slip_gain"),
    "reach_speed": ("pick_and_place", "reach_speed"),
    "lift": ("pick_and_place", "lift"),
    "slow_speed": ("pick_and_place", "slow_speed"),
    "partition": ("box_and_blocks", "partition"),
    "object_xy": ("pick_and_place", "object_xy"),
    "carry": ("pick_and_place", "carry"),
    "approach_roll": ("pick_and_place", "approach", "roll"),
    "approach_pitch": ("pick_and_place", "approach", "pitch"),
}
DESIGNS = ("grid", "random")
#: What a suite of parts gives every part that does not give its own.
SHARED = ("name", "design", "trials", "repetitions", "seed", "timing")


def _set(config, path: tuple, value):
    """A copy of the (frozen) dataclass ``config`` with the field at ``path`` (its names,
    outermost first) set to ``value``."""
    head, *rest = path
    inner = _set(getattr(config, head), tuple(rest), value) if rest else value
    return replace(config, **{head: inner})


class SuiteError(ValueError):
    """A suite file that cannot be run; the message names the field."""


class Part(NamedTuple):
    """A suite's trials of one task: their rows (factor values, ``trial`` and ``seed``),
    the objects they name and the trial each row starts from."""

    rows: list
    objects: dict
    base: TrialSpec


def load_suite(path) -> dict:
    """A suite file's contents, checked (:class:`SuiteError` names what is wrong); a suite
    of ``parts`` has each part checked, with what it shares from the top."""
    path = Path(path)
    try:
        data = load_yaml(path, "suite")
    except FileFault as exc:
        raise SuiteError(str(exc)) from None
    if not isinstance(data, dict):
        raise SuiteError(f"{path}: needs a mapping 'factors' (or a list 'parts')")
    data.setdefault("name", path.stem)
    if "parts" not in data:
        return _checked_part(path, data)
    parts = data["parts"]
    if not isinstance(parts, list) or not parts or not all(isinstance(p, dict)
                                                           for p in parts):
        raise SuiteError(f"{path}: 'parts' must be a list of suites, each a mapping")
    shared = {k: data[k] for k in SHARED if k in data}
    data["parts"] = [_checked_part(f"{path}: parts[{i}]", {**shared, **part})
                     for i, part in enumerate(parts)]
    return data


def _checked_part(path, data: dict) -> dict:
    """A suite of one task, checked (``path`` names it in an error)."""
    if not isinstance(data.get("factors"), dict):
        raise SuiteError(f"{path}: needs a mapping 'factors'")
    unknown = sorted(set(data["factors"]) - set(FACTORS))
    if unknown:
        raise SuiteError(f"{path}: unknown factor(s) {unknown}; factors: {sorted(FACTORS)}")
    if data.get("design", "grid") not in DESIGNS:
        raise SuiteError(f"{path}: design '{data.get('design')}': one of {DESIGNS}")
    for key in ("trials", "repetitions", "seed"):
        value = data.get(key, 1)
        if not isinstance(value, int) or value < (0 if key == "seed" else 1):
            raise SuiteError(f"{path}: '{key}' = {value!r} must be an integer >= "
                             f"{0 if key == 'seed' else 1}")
    if data.get("task", "grasp") not in TASKS:
        raise SuiteError(f"{path}: task '{data.get('task')}': one of {TASKS}")
    _check_factors(path, data)
    _approaches(path, data)
    timing = data.get("timing", {})
    unknown = sorted(set(timing) - {f for f in TrialTiming.__dataclass_fields__})
    if not isinstance(timing, dict) or unknown:
        raise SuiteError(f"{path}: 'timing' names unknown phase(s) {unknown}; phases: "
                         f"{list(TrialTiming.__dataclass_fields__)}")
    return data


def _check_factors(path, data: dict) -> None:
    """Every factor's values as the node parameter each becomes accepts them
    (:mod:`emg_hand_sim.evaluation.factors`), every grasp in the grasp library, every
    object named among ``objects`` and one hand_sim would take, every model file
    readable."""
    factors, objects = data["factors"], data.get("objects", {})
    suits = data.get("objects_for", {})
    try:
        for name, values in factors.items():
            check_factor(name, values)
        for name, obj in objects.items():
            check_object(name, obj)
    except ValueError as exc:
        raise SuiteError(f"{path}: {exc}") from None
    library = list(load_grasps(config_path("", "grasps.yaml")))
    for grasp in _listed(factors.get("grasp", [])) + list(suits):
        if grasp not in library:
            raise SuiteError(f"{path}: grasp '{grasp}' is not in the grasp library; "
                             f"grasps: {', '.join(library)}")
        if suits and grasp not in suits:
            raise SuiteError(f"{path}: grasp '{grasp}' has no objects in 'objects_for'")
    for name in _listed(factors.get("object", [])) + [o for v in suits.values() for o in v]:
        if name not in objects:
            raise SuiteError(f"{path}: object '{name}' is not among 'objects'")
    for model in _listed(factors.get("model_file", [])):
        try:
            ClassifierModel.load(config_path(model, "default_model.json"))
        except ModelFileError as exc:
            raise SuiteError(f"{path}: factor 'model_file': {exc}") from None


def _approaches(path, data: dict) -> tuple:
    """The suite's ``approaches`` as (key, :class:`Approach`) pairs (a key a grasp, or
    "grasp:object"), each checked."""
    given = data.get("approaches", {})
    if not isinstance(given, dict):
        raise SuiteError(f"{path}: 'approaches' must map grasps to approaches")
    library = list(load_grasps(config_path("", "grasps.yaml")))
    pairs = []
    for key, value in given.items():
        grasp, _, obj = str(key).partition(":")
        if grasp not in library:
            raise SuiteError(f"{path}: approaches: grasp '{grasp}' is not in the grasp "
                             f"library; grasps: {', '.join(library)}")
        if obj and obj not in data.get("objects", {}):
            raise SuiteError(f"{path}: approaches: {key}: object '{obj}' is not among "
                             f"'objects'")
        try:
            value = dict(value)
            if "at" in value:
                value["at"] = tuple(float(x) for x in value["at"])
            pairs.append((str(key), Approach(**value)))
        except (TypeError, ValueError) as exc:
            raise SuiteError(f"{path}: approaches: {key}: {exc}; fields: "
                             f"{list(Approach.__dataclass_fields__)}") from None
    return tuple(pairs)


def _listed(values) -> list:
    """A factor's values as a list (one value, or a list of them)."""
    return list(values) if isinstance(values, list) else [values]


def base_spec(suite: dict) -> TrialSpec:
    """The trial every row of the suite starts from: the defaults, the suite's task,
    timing and approaches."""
    return TrialSpec(task=suite.get("task", "grasp"),
                     timing=TrialTiming(**{k: float(v) for k, v in
                                           suite.get("timing", {}).items()}),
                     pick_and_place=PickAndPlace(
                         approaches=_approaches(Path(suite.get("name", "suite")), suite)))


def _values(name: str, spec, rng, n: int):
    """A factor's values: its list, a range's ``steps`` points (grid), or ``n`` draws."""
    if isinstance(spec, dict) and "range" in spec:
        lo, hi = spec["range"]
        if rng is not None:
            return list(rng.uniform(lo, hi, n))
        return list(np.linspace(lo, hi, int(spec.get("steps", 3))))
    values = spec if isinstance(spec, list) else [spec]
    if not values:
        raise SuiteError(f"factor '{name}' has no value")
    if rng is not None:
        return [values[i] for i in rng.integers(0, len(values), n)]
    return values


def combinations(suite: dict, first: int = 0) -> list[dict]:
    """Every trial's factor values of a suite of one task (with ``trial`` its number,
    counted from ``first``, and ``seed`` its seed)."""
    factors = suite["factors"]
    names = list(factors)
    if suite.get("design", "grid") == "grid":
        rows = [dict(zip(names, combo)) for combo in itertools.product(
            *(_values(k, factors[k], None, 0) for k in names))]
        suits = suite.get("objects_for")
        if suits:
            rows = [{**r, "object": o} for r in rows for o in suits.get(r.get("grasp"), [])]
    else:
        n = suite.get("trials", 1)
        rng = np.random.default_rng([suite.get("seed", 0), 7])
        columns = {k: _values(k, factors[k], rng, n) for k in names}
        rows = [{k: columns[k][i] for k in names} for i in range(n)]
    out = []
    for row in rows:
        for _ in range(suite.get("repetitions", 1)):
            k = first + len(out)
            out.append({**row, "trial": k, "seed": suite.get("seed", 0) + k})
    return out


def suite_parts(suite: dict) -> list[Part]:
    """A loaded suite's trials, a :class:`Part` per task (one for a suite without
    ``parts``), numbered through the parts."""
    out, first = [], 0
    for part in suite.get("parts", [suite]):
        rows = combinations(part, first)
        out.append(Part(rows, part.get("objects", {}), base_spec(part)))
        first += len(rows)
    return out


def trial_spec(row: dict, objects: dict, base: TrialSpec = TrialSpec()) -> TrialSpec:
    """The trial of one row of factor values: the object first (a factor of its own, its
    mass, then applies to it), then the others, then the approach its grasp takes to its
    object and the approach's own factors on top."""
    values = {k: v for k, v in row.items() if k not in ("trial", "seed")}
    own = {k: values.pop(k) for k in list(values) if k.startswith("approach_")}
    spec = _applied(replace(base, seed=int(row["seed"])),
                    sorted(values.items(), key=lambda item: item[0] != "object"),
                    objects, row["trial"])
    if spec.disturbance not in DISTURBANCES or not math.isfinite(spec.level):
        raise SuiteError(f"trial {row['trial']}: bad disturbance or level")
    task = spec.pick_and_place
    spec = replace(spec, pick_and_place=replace(
        task, approach=task.approach_for(spec.grasp, str(row.get("object", "")))))
    return _applied(spec, own.items(), objects, row["trial"])


def _applied(spec: TrialSpec, values, objects: dict, trial: int) -> TrialSpec:
    """``spec`` with each (factor, value) of ``values`` set, in order."""
    for name, value in values:
        target = FACTORS[name]
        if name == "object":
            o = objects[value]
            value = ObjectSpec(o.get("shape", "box"), tuple(o["size"]),
                               float(o.get("mass", ObjectSpec().mass)),
                               tuple(o.get("position", ObjectSpec().position)))
        elif name in VECTORS:
            value = tuple(float(x) for x in value)
        elif isinstance(value, (float, np.floating)):
            value = float(value)
        try:
            spec = _set(spec, target if isinstance(target, tuple) else (target,), value)
        except (TypeError, ValueError) as exc:
            raise SuiteError(f"trial {trial}: factor '{name}': {exc}") from None
    return spec


def suite_trial(path, trial: int) -> TrialSpec:
    """Trial number ``trial`` of the suite file at ``path``, as ``hand-eval`` runs it
    (:class:`SuiteError` for a bad file or a trial it does not have)."""
    parts = suite_parts(load_suite(path))
    for part in parts:
        if part.rows and part.rows[0]["trial"] <= trial <= part.rows[-1]["trial"]:
            return trial_spec(part.rows[trial - part.rows[0]["trial"]], part.objects,
                              part.base)
    last = parts[-1].rows[-1]["trial"] if parts[-1].rows else -1
    raise SuiteError(f"{path}: trial {trial}: the suite has trials 0 to {last}")
