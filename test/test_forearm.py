"""The synthetic forearm: reproducible, chunk-invariant, band-limited, class-specific."""
import numpy as np
import pytest
from scipy import signal

from emg_hand_sim.forearm.synthesis import ForearmConfig, SyntheticForearm, all_classes
from emg_hand_sim.forearm.scenario import Scenario, ScenarioError


def run(arm, plan):
    out = []
    for cls, level, n in plan:
        arm.set_intent(cls, level)
        out.append(arm.generate(n))
    return np.vstack(out)


PLAN = [("rest", 0.0, 700), ("hand_close", 0.7, 1500), ("wrist_pronation", 0.3, 800)]


def test_same_seeds_same_signal_any_chunking():
    a = run(SyntheticForearm(), PLAN)
    b = SyntheticForearm()
    parts = []
    for cls, level, n in PLAN:
        b.set_intent(cls, level)
        k = 0
        for size in (1, 13, 200, 5000):
            take = min(size, n - k)
            if take > 0:
                parts.append(b.generate(take))
                k += take
    assert np.allclose(a, np.vstack(parts), rtol=0, atol=1e-15)
    c = run(SyntheticForearm(ForearmConfig(session_seed=2)), PLAN)
    assert not np.allclose(a, c)


def test_emg_energy_mostly_in_20_450_hz_band():
    cfg = ForearmConfig(powerline_amplitude=0, ecg_amplitude=0, motion_artifact_rate=0,
                        baseline_wander_amplitude=0, amplifier_noise=0)
    arm = SyntheticForearm(cfg)
    arm.set_intent("hand_close", 1.0)
    arm.generate(500)
    x = arm.generate(20000)
    f, p = signal.welch(x[:, 0], fs=1000.0, nperseg=1024)
    band = (f >= 20) & (f <= 450)
    assert p[band].sum() / p.sum() > 0.9


def test_amplitude_follows_level_and_activation_dynamics():
    cfg = ForearmConfig(powerline_amplitude=0, ecg_amplitude=0, motion_artifact_rate=0,
                        baseline_wander_amplitude=0)
    arm = SyntheticForearm(cfg)
    x = run(arm, [("rest", 0, 1000), ("hand_close", 0.5, 2000), ("hand_close", 1.0, 2000)])

    def r(s):
        return np.sqrt(np.mean(x[s] ** 2))

    rest, half, full = r(slice(500, 1000)), r(slice(2000, 3000)), r(slice(4000, 5000))
    assert full == pytest.approx(2 * half, rel=0.15)
    assert rest < 0.1 * half
    # Onset: ~tau_onset = 40 ms to 63 %; after 20 ms well below the plateau, after 200 ms at it.
    early, late = r(slice(1000, 1020)), r(slice(1200, 1400))
    assert early < 0.75 * half and late > 0.85 * half


def test_each_class_has_its_own_spatial_pattern():
    arm = SyntheticForearm(ForearmConfig(powerline_amplitude=0, ecg_amplitude=0,
                                         motion_artifact_rate=0, baseline_wander_amplitude=0))
    patterns = {}
    for cls in all_classes():
        if cls == "rest":
            continue
        arm.set_intent(cls, 0.8)
        arm.generate(300)
        x = arm.generate(2000)
        v = np.sqrt(np.mean(x ** 2, axis=0))
        patterns[cls] = v / np.linalg.norm(v)
    names = list(patterns)
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            cos = float(patterns[names[i]] @ patterns[names[j]])
            assert cos < 0.995, (names[i], names[j], cos)


def test_electrode_shift_rotates_the_pattern():
    base = dict(powerline_amplitude=0, ecg_amplitude=0, motion_artifact_rate=0,
                baseline_wander_amplitude=0, gain_spread=0)
    pats = []
    for shift in (0.0, 45.0):
        arm = SyntheticForearm(ForearmConfig(electrode_shift_deg=shift, **base))
        arm.set_intent("hand_close", 1.0)
        arm.generate(300)
        pats.append(np.sqrt(np.mean(arm.generate(4000) ** 2, axis=0)))
    # 45 degrees with 8 electrodes: channel c now sees what channel c+1 saw... or c-1.
    rolled = [np.roll(pats[0], k) for k in (-1, 1)]
    errs = [np.linalg.norm(r - pats[1]) / np.linalg.norm(pats[1]) for r in rolled]
    assert min(errs) < 0.1
    assert np.linalg.norm(pats[0] - pats[1]) / np.linalg.norm(pats[1]) > 0.3


def test_noise_sources_present_at_rest():
    arm = SyntheticForearm(ForearmConfig(baseline_wander_amplitude=0, motion_artifact_rate=0,
                                         ecg_amplitude=0, amplifier_noise=0))
    x = arm.generate(10000)[:, 0]
    f, p = signal.welch(x, fs=1000.0, nperseg=2000)
    assert p[np.argmin(np.abs(f - 50))] > 100 * np.median(p)       # power line
    arm60 = SyntheticForearm(ForearmConfig(powerline_frequency=60.0, baseline_wander_amplitude=0,
                                           motion_artifact_rate=0, ecg_amplitude=0))
    f, p = signal.welch(arm60.generate(10000)[:, 0], fs=1000.0, nperseg=2000)
    assert p[np.argmin(np.abs(f - 60))] > 100 * np.median(p)
    ecg = SyntheticForearm(ForearmConfig(powerline_amplitude=0, baseline_wander_amplitude=0,
                                         motion_artifact_rate=0, amplifier_noise=0))
    y = ecg.generate(6000)[:, 0]
    peaks, _ = signal.find_peaks(np.abs(y), height=0.5 * np.abs(y).max(), distance=300)
    assert 6 <= len(peaks) // 1 <= 16                               # ~70 bpm, biphasic


def test_bad_intent_and_level_rejected():
    arm = SyntheticForearm()
    with pytest.raises(ValueError, match="unknown intent class 'fly'"):
        arm.set_intent("fly", 0.5)
    with pytest.raises(ValueError, match="outside"):
        arm.set_intent("hand_open", 1.5)
    with pytest.raises(ValueError, match="sample_rate"):
        ForearmConfig(sample_rate=100.0)


def test_scenario_timing_and_validation(tmp_path):
    s = Scenario.from_dict({"steps": [{"intent": "rest", "level": 0, "duration": 1.0},
                                      {"intent": "hand_close", "level": 0.5, "duration": 0.5}]},
                           known_intents=all_classes())
    assert s.intent_at(0.99) == ("rest", 0.0)
    assert s.intent_at(1.0) == ("hand_close", 0.5)
    assert s.intent_at(1.6) == ("rest", 0.0) and s.finished(1.6)
    loop = Scenario(s.steps, loop=True)
    assert loop.intent_at(2.6) == ("hand_close", 0.5) and not loop.finished(100)
    for bad, msg in [({"steps": [{"intent": "x", "duration": 1}]}, "unknown intent"),
                     ({"steps": [{"intent": "rest", "level": 2, "duration": 1}]}, "level 2"),
                     ({"steps": [{"intent": "rest", "duration": 0}]}, "must be > 0"),
                     ({"steps": []}, "at least one step")]:
        with pytest.raises(ScenarioError, match=msg):
            Scenario.from_dict(bad, known_intents=all_classes())
    f = tmp_path / "broken.yaml"
    f.write_text("steps: [\n")
    with pytest.raises(ScenarioError, match="is not YAML: .* at line 2"):
        Scenario.load(f)
    with pytest.raises(ScenarioError, match="cannot read scenario"):
        Scenario.load(tmp_path / "missing.yaml")
    # The shipped scenarios load.
    from pathlib import Path
    for path in (Path(__file__).parents[1] / "config").glob("scenario_*.yaml"):
        Scenario.load(path, known_intents=all_classes())


def test_a_noise_seed_is_another_recording_of_the_same_session():
    base = ForearmConfig()
    a, b = SyntheticForearm(base), SyntheticForearm(base.with_(noise_seed=5))
    same = SyntheticForearm(base.with_(noise_seed=0))
    for arm in (a, b, same):
        arm.set_intent("hand_close", 0.6)
    xa, xb, x0 = a.generate(2000), b.generate(2000), same.generate(2000)
    np.testing.assert_array_equal(xa, x0)              # 0: the session's own
    assert np.array_equal(a.mixing, b.mixing)          # the same user, the same session
    assert not np.allclose(xa, xb)                     # another realisation
    # ... of the same contraction: on the two channels it dominates (the weaker ones
    # carry mostly artefacts, which differ), the RMS agree within 2 s of randomness.
    ra, rb = np.sqrt((xa ** 2).mean(0)), np.sqrt((xb ** 2).mean(0))
    strong = np.argsort(ra)[-2:]
    assert set(strong) == set(np.argsort(rb)[-2:])
    np.testing.assert_allclose(rb[strong], ra[strong], rtol=0.25)
