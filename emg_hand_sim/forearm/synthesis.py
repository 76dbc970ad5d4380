"""Synthetic forearm: multi-channel surface EMG from a user intent (pure Python, seeded).

The model follows what Peerdeman et al. (Section II) say the electrodes pick up: a small
myoelectric potential buried in cardiac noise, environment noise and motion artefacts.

Sources
    ``M`` virtual forearm muscles (:data:`MUSCLES`), each at an angle around the forearm.
    Every motion class is a *muscle synergy*: a weight per muscle (:data:`SYNERGIES`).
    Muscle ``m`` contributes band-limited Gaussian noise ``n_m(t)`` (4th-order
    Butterworth band-pass, 20-450 Hz, the energy band of surface EMG) scaled by its
    activation ``a_m(t)``.
Activation dynamics
    ``a_m`` follows the commanded level ``u_m = level * weight_m`` through a first-order
    activation/deactivation model (time constant ``tau_onset`` while rising,
    ``tau_offset`` while falling; Zajac 1989), multiplied by a slow random fluctuation of
    the contraction (``fluctuation``, low-passed below 2 Hz), plus a tonic level at rest.
Electrode ring
    ``N`` bipolar electrodes evenly spaced around the forearm. Channel ``c`` sees muscle
    ``m`` with gain ``exp(kappa (cos(theta_c - phi_m) - 1))`` (volume conduction falls with
    angular distance), so neighbouring channels share crosstalk.
Noise, as the paper names it
    power-line interference at 50 or 60 Hz (with a 3rd harmonic), cardiac artefacts (a
    QRS-like pulse train at the heart rate, stronger on some channels), motion artefacts
    (random low-frequency transients, more likely when the intent changes), baseline
    wander (below 0.5 Hz), and white electrode/amplifier noise.
Session variability
    ``electrode_shift_deg`` rotates the electrode ring against the muscles (donning the
    socket again), ``gain_spread`` draws a log-normal gain per channel (skin impedance);
    both come from ``session_seed``, while the muscles (the "subject") come from
    ``subject_seed``. A classifier can so be tested on a session it was not trained on.
    ``noise_seed`` draws another realisation of the signal's random processes within the
    session (another recording, or trial, of the same user on the same day).

Output is in volts at the amplifier input. Generation is chunk-invariant: for the same
seeds and intents, any split of the samples into chunks yields the same signal.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np
from scipy import signal

# Virtual muscles: name -> (angle around the forearm in degrees, 0 = volar midline,
# positive towards the ulnar side; relative depth factor of its surface signal).
MUSCLES: dict[str, tuple[float, float]] = {
    "flexor_digitorum_superficialis": (20.0, 1.0),
    "flexor_digitorum_profundus": (55.0, 0.7),
    "flexor_carpi_ulnaris": (90.0, 0.9),
    "extensor_carpi_ulnaris": (135.0, 0.9),
    "extensor_digiti_minimi": (160.0, 0.7),
    "extensor_digitorum": (185.0, 1.0),
    "extensor_pollicis_longus": (210.0, 0.7),
    "abductor_pollicis_longus": (235.0, 0.8),
    "extensor_carpi_radialis": (260.0, 0.9),
    "brachioradialis": (285.0, 0.9),
    "pronator_teres": (315.0, 0.8),
    "flexor_carpi_radialis": (340.0, 1.0),
    "supinator": (225.0, 0.6),
    "flexor_pollicis_longus": (0.0, 0.7),
}

# Motion classes as muscle synergies (weights 0..1 at full contraction).
SYNERGIES: dict[str, dict[str, float]] = {
    "rest": {},
    "hand_close": {"flexor_digitorum_superficialis": 1.0, "flexor_digitorum_profundus": 0.8,
                   "flexor_pollicis_longus": 0.5},
    "hand_open": {"extensor_digitorum": 1.0, "extensor_digiti_minimi": 0.6,
                  "extensor_pollicis_longus": 0.5},
    "wrist_flexion": {"flexor_carpi_radialis": 1.0, "flexor_carpi_ulnaris": 0.8},
    "wrist_extension": {"extensor_carpi_radialis": 1.0, "extensor_carpi_ulnaris": 0.8},
    "wrist_pronation": {"pronator_teres": 1.0, "flexor_carpi_radialis": 0.3},
    "wrist_supination": {"supinator": 1.0, "brachioradialis": 0.7},
    # Grasp selections: distinct co-contraction gestures, one per grasp type.
    "select_lateral": {"abductor_pollicis_longus": 0.9, "flexor_digitorum_profundus": 0.6},
    "select_tripod": {"extensor_pollicis_longus": 0.8, "flexor_digitorum_superficialis": 0.5,
                      "flexor_carpi_ulnaris": 0.4},
    "select_power": {"flexor_digitorum_superficialis": 0.7, "extensor_carpi_ulnaris": 0.7,
                     "brachioradialis": 0.4},
    "select_spherical": {"extensor_digitorum": 0.6, "flexor_digitorum_profundus": 0.6,
                         "pronator_teres": 0.4},
    "select_pinch": {"flexor_pollicis_longus": 0.9, "extensor_digiti_minimi": 0.6},
    "select_hook": {"flexor_digitorum_profundus": 0.9, "extensor_carpi_radialis": 0.6},
    "select_point": {"extensor_digitorum": 0.5, "flexor_carpi_ulnaris": 0.6,
                     "flexor_pollicis_longus": 0.6},
}

MOTION_CLASSES = ("rest", "hand_open", "hand_close", "wrist_pronation", "wrist_supination",
                  "wrist_flexion", "wrist_extension")
GRASP_SELECT_PREFIX = "select_"


def all_classes() -> tuple[str, ...]:
    """Every intent class the synthetic forearm knows: motions, then grasp selections."""
    return MOTION_CLASSES + tuple(c for c in SYNERGIES if c.startswith(GRASP_SELECT_PREFIX))


@dataclass(frozen=True)
class ForearmConfig:
    """Parameters of the synthetic forearm, with their units. Defaults aim at realism."""

    channels: int = 8                      # [1] electrodes on the ring
    sample_rate: float = 1000.0            # [Hz]
    emg_amplitude: float = 300e-6          # [V] RMS at full contraction, nearest electrode
    kappa: float = 2.5                     # [1] angular concentration of volume conduction
    tau_onset: float = 0.04                # [s] activation time constant
    tau_offset: float = 0.08               # [s] deactivation time constant
    tonic_level: float = 0.01              # [1] activation at rest (fraction of maximum)
    fluctuation: float = 0.1               # [1] relative slow fluctuation of contraction
    powerline_frequency: float = 50.0      # [Hz] 50 or 60
    powerline_amplitude: float = 20e-6     # [V] amplitude of the fundamental
    ecg_amplitude: float = 40e-6           # [V] peak of the QRS-like cardiac artefact
    heart_rate: float = 70.0               # [1/min]
    motion_artifact_rate: float = 0.2      # [1/s] spontaneous motion artefacts
    motion_artifact_amplitude: float = 150e-6  # [V]
    baseline_wander_amplitude: float = 100e-6  # [V] RMS of the wander below 0.5 Hz
    amplifier_noise: float = 3e-6          # [V] RMS white noise per channel
    electrode_shift_deg: float = 0.0       # [deg] rotation of the ring against the muscles
    gain_spread: float = 0.1               # [1] log-normal sigma of per-channel gain
    subject_seed: int = 1                  # the "subject": muscle placement details
    session_seed: int = 1                  # the session: noise, gains
    # the realisation of the signal's random processes (sources, fluctuation, artefacts,
    # noise) within the session, one per recording or trial; 0: the session's own
    noise_seed: int = 0

    def __post_init__(self):
        checks = {
            "channels": (1, 64), "sample_rate": (200.0, 4000.0), "emg_amplitude": (0.0, 0.1),
            "kappa": (0.0, 50.0), "tau_onset": (1e-4, 1.0), "tau_offset": (1e-4, 1.0),
            "tonic_level": (0.0, 0.5), "fluctuation": (0.0, 1.0),
            "powerline_frequency": (0.0, 1000.0), "powerline_amplitude": (0.0, 0.1),
            "ecg_amplitude": (0.0, 0.1), "heart_rate": (20.0, 220.0),
            "motion_artifact_rate": (0.0, 100.0), "motion_artifact_amplitude": (0.0, 0.1),
            "baseline_wander_amplitude": (0.0, 0.1), "amplifier_noise": (0.0, 0.1),
            "electrode_shift_deg": (-360.0, 360.0), "gain_spread": (0.0, 2.0),
            "noise_seed": (0, 2**31 - 1),
        }
        for name, (lo, hi) in checks.items():
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise ValueError(f"forearm parameter '{name}' = {v!r} outside [{lo:g}, {hi:g}]")

    def with_(self, **kw) -> "ForearmConfig":
        return replace(self, **kw)

    def with_noise_scale(self, k: float) -> "ForearmConfig":
        """Every noise source (amplifier noise, power line, cardiac and motion artefacts,
        baseline wander) scaled by ``k``, the motion artefacts at most 0.1 V."""
        return replace(self, amplifier_noise=self.amplifier_noise * k,
                       powerline_amplitude=self.powerline_amplitude * k,
                       ecg_amplitude=self.ecg_amplitude * k,
                       motion_artifact_amplitude=min(0.1, self.motion_artifact_amplitude * k),
                       baseline_wander_amplitude=self.baseline_wander_amplitude * k)

    @classmethod
    def field_names(cls) -> list[str]:
        return [f.name for f in fields(cls)]


def _unit_variance_scale(sos: np.ndarray) -> float:
    """Gain that gives the filter's response to unit white noise unit variance.

    The output variance is the mean of |H(f)|^2 over [0, Nyquist].
    """
    _, h = signal.sosfreqz(sos, worN=1 << 16)
    return 1.0 / math.sqrt(max(float(np.mean(np.abs(h) ** 2)), 1e-300))


class FilteredNoise:
    """A stream of white noise from its own generator through a filter (second-order
    sections), scaled, served in any chunks: the same samples as filtering each chunk as
    it is asked for, filtered a block at a time (one filter call per :attr:`BLOCK`
    samples, not one per chunk: the call's own cost exceeds a small chunk's filtering)."""

    BLOCK = 1000    # samples

    def __init__(self, rng: np.random.Generator, sos: np.ndarray, width: int, scale: float):
        self._rng, self._sos, self._width, self._scale = rng, sos, width, scale
        self._zi = np.zeros((sos.shape[0], 2, width))
        self._block = np.empty((0, width))
        self._used = 0

    def take(self, n: int) -> np.ndarray:
        """The next ``n`` samples, shape (n, width)."""
        out, k = np.empty((n, self._width)), 0
        while k < n:
            if self._used == len(self._block):
                y, self._zi = signal.sosfilt(self._sos, self._rng.standard_normal(
                    (self.BLOCK, self._width)), axis=0, zi=self._zi)
                y *= self._scale
                self._block, self._used = y, 0
            part = min(n - k, len(self._block) - self._used)
            out[k:k + part] = self._block[self._used:self._used + part]
            k += part
            self._used += part
        return out


class SyntheticForearm:
    """Streaming generator of surface EMG from a user intent."""

    def __init__(self, config: ForearmConfig = ForearmConfig(), classes=None):
        self.cfg = config
        self.classes = tuple(classes) if classes is not None else all_classes()
        unknown = [c for c in self.classes if c not in SYNERGIES]
        if unknown:
            raise ValueError(f"unknown intent class(es) {unknown}; known: {list(SYNERGIES)}")
        fs = config.sample_rate
        self.muscles = list(MUSCLES)
        m, n = len(self.muscles), config.channels
        subject = np.random.default_rng([config.subject_seed, 7])
        session = np.random.default_rng([config.session_seed, config.subject_seed, 11])
        # Muscle angles: the table's, with a small subject-specific anatomical variation.
        phi = np.deg2rad([MUSCLES[k][0] for k in self.muscles]) + subject.normal(0, 0.05, m)
        depth = np.array([MUSCLES[k][1] for k in self.muscles]) * np.exp(subject.normal(0, .1, m))
        theta = 2 * np.pi * np.arange(n) / n + np.deg2rad(config.electrode_shift_deg)
        gain_c = np.exp(session.normal(0.0, config.gain_spread, n))
        # mixing[m, c]: contribution of muscle m to channel c, in volts RMS at full
        # activation: a muscle of depth factor 1 right under an electrode gives
        # emg_amplitude on it (before the channel's gain spread).
        self.mixing = (config.emg_amplitude * depth[:, None] * gain_c[None, :]
                       * np.exp(config.kappa * (np.cos(theta[None, :] - phi[:, None]) - 1.0)))
        # Per-class synergy weights.
        self.weights = {c: np.array([SYNERGIES[c].get(k, 0.0) for k in self.muscles])
                        for c in SYNERGIES}
        # Band-limited EMG sources (band capped below Nyquist for low sample rates).
        hi = min(450.0, 0.45 * fs)
        self._src_sos = signal.butter(4, [20.0, hi], btype="bandpass", fs=fs, output="sos")
        # Unit-variance scaling of the band-passed white noise.
        self._src_scale = _unit_variance_scale(self._src_sos)
        self._fluct_sos = signal.butter(2, 2.0, fs=fs, output="sos")
        self._wander_sos = signal.butter(2, [0.05, 0.5], btype="bandpass", fs=fs, output="sos")
        self._fluct_scale = _unit_variance_scale(self._fluct_sos)
        self._wander_scale = _unit_variance_scale(self._wander_sos)
        self._motion_sos = signal.butter(2, 8.0, fs=fs, output="sos")
        self._motion_zi = np.zeros((self._motion_sos.shape[0], 2, n))
        impulse = np.zeros(int(fs))
        impulse[0] = 1.0
        self._motion_scale = 1.0 / np.max(np.abs(signal.sosfilt(self._motion_sos, impulse)))
        # Spatial profiles of the artefacts across channels (fixed per session).
        self._ecg_gain = 0.3 + 0.7 * (0.5 + 0.5 * np.cos(theta - session.uniform(0, 2 * np.pi)))
        self._motion_gain = session.uniform(0.3, 1.0, n)
        self._line_phase = session.uniform(0, 2 * np.pi)
        # One random stream per use, so that any chunking draws the same numbers.
        seq = np.random.SeedSequence([config.session_seed, config.subject_seed, 13]
                                     + ([config.noise_seed] if config.noise_seed else []))
        (src_rng, fluct_rng, wander_rng, self._hit_rng, self._sign_rng,
         self._pending_rng, self._amp_rng) = [np.random.default_rng(s) for s in seq.spawn(7)]
        self._src = FilteredNoise(src_rng, self._src_sos, m, self._src_scale)
        self._fluct = FilteredNoise(fluct_rng, self._fluct_sos, m,
                                    config.fluctuation * self._fluct_scale)
        self._wander = FilteredNoise(wander_rng, self._wander_sos, n,
                                     config.baseline_wander_amplitude * self._wander_scale)
        self._activation = np.full(m, config.tonic_level)
        self._target = np.full(m, config.tonic_level)
        self._intent = ("rest", 0.0)
        self._pending_motion = 0.0
        self._beat_phase = session.uniform(0, 1)
        self.samples_done = 0

    @property
    def intent(self) -> tuple[str, float]:
        return self._intent

    def set_intent(self, cls: str, level: float) -> None:
        """Command a motion class at a contraction level in [0, 1] from the next sample."""
        if cls not in self.weights:
            raise ValueError(f"unknown intent class '{cls}'; known: {list(self.weights)}")
        if not (math.isfinite(level) and 0.0 <= level <= 1.0):
            raise ValueError(f"contraction level {level!r} outside [0, 1]")
        if (cls, level) != self._intent:
            # A change of gesture often moves the electrodes on the skin.
            self._pending_motion += 0.5
        self._intent = (cls, float(level))
        self._target = np.maximum(level * self.weights[cls], self.cfg.tonic_level)

    def generate(self, n: int) -> np.ndarray:
        """The next ``n`` samples, shape (n, channels), in volts."""
        cfg = self.cfg
        fs = cfg.sample_rate
        m, c = self.mixing.shape
        t = (self.samples_done + np.arange(n)) / fs
        src, fl = self._src.take(n), self._fluct.take(n)
        # Activation: first-order dynamics, exact per-sample update (vectorised by runs).
        act = np.empty((n, m))
        a = self._activation
        rising = self._target > a
        tau = np.where(rising, cfg.tau_onset, cfg.tau_offset)
        decay = np.exp(-np.arange(1, n + 1)[:, None] / (fs * tau[None, :]))
        act[:] = self._target + (a - self._target) * decay
        self._activation = act[-1].copy()
        amp = act * np.clip(1.0 + fl, 0.0, None)
        emg = (amp * src) @ self.mixing
        # Power line, with a third harmonic.
        if cfg.powerline_amplitude > 0 and cfg.powerline_frequency > 0:
            w = 2 * np.pi * cfg.powerline_frequency * t + self._line_phase
            line = cfg.powerline_amplitude * (np.sin(w) + np.sin(3 * w) / 3.0)
            emg += line[:, None] * (0.5 + 0.5 * self._motion_gain[None, :])
        # Cardiac artefact: a narrow biphasic pulse per beat.
        if cfg.ecg_amplitude > 0:
            beats = self._beat_phase + t * cfg.heart_rate / 60.0
            ph = (beats % 1.0) - 0.5          # beat at phase 0.5 of each cycle
            width = 0.012 * cfg.heart_rate / 60.0  # ~12 ms in seconds -> phase units
            qrs = -ph / width * np.exp(0.5 - 0.5 * (ph / width) ** 2)
            emg += cfg.ecg_amplitude * qrs[:, None] * self._ecg_gain[None, :]
        # Baseline wander.
        if cfg.baseline_wander_amplitude > 0:
            emg += self._wander.take(n)
        # Motion artefacts: impulses (spontaneous, or pending from an intent change) shaped by
        # an 8 Hz low-pass into smooth transients.
        impulses = np.zeros((n, c))
        p = cfg.motion_artifact_rate / fs
        hits = self._hit_rng.random(n) < p
        if self._pending_motion > 0 and n > 0:
            if self._pending_rng.random() < self._pending_motion:
                hits[0] = True
            self._pending_motion = 0.0
        k = np.flatnonzero(hits)
        if k.size:
            sign = np.where(self._sign_rng.random(k.size) < 0.5, -1.0, 1.0)
            impulses[k] = (sign[:, None] * self._motion_gain[None, :]
                           * cfg.motion_artifact_amplitude * self._motion_scale)
        mo, self._motion_zi = signal.sosfilt(
            self._motion_sos, impulses, axis=0, zi=self._motion_zi)
        emg += mo
        emg += cfg.amplifier_noise * self._amp_rng.standard_normal((n, c))
        self.samples_done += n
        return emg
