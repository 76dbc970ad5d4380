"""Access to the LibEMG reference environment (tools/ref_env.sh) from the tests."""
import subprocess
from functools import lru_cache
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


@lru_cache(maxsize=1)
def ref_python() -> str:
    """Python of the reference environment, created on first use."""
    out = subprocess.run(["bash", str(ROOT / "tools" / "ref_env.sh")], check=True,
                         capture_output=True, text=True)
    return out.stdout.strip().splitlines()[-1]


def libemg_features(tmpdir: Path, windows: np.ndarray, features, fs: float, **extra) -> dict:
    src, dst = Path(tmpdir) / "libemg_in.npz", Path(tmpdir) / "libemg_out.npz"
    np.savez(src, windows=windows, features=np.array(list(features)), fs=np.array(fs),
             **{k: np.array(v) for k, v in extra.items()})
    subprocess.run([ref_python(), str(ROOT / "test" / "reference" / "libemg_features.py"),
                    str(src), str(dst)], check=True, capture_output=True)
    with np.load(dst) as data:
        return {k: data[k] for k in data.files}
