"""Compile the simulator's kernels the test suite calls, before pytest starts (``make
test`` runs this beside the reference environment's set-up): numba caches them in the
source tree, so that no test spends its time compiling. The one-call step under both
laws of the normal forces, the links' states, and the step's stages called one by one as
``test/test_simulation.py`` calls them."""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "test")]

from emg_hand_sim.simulator.simulation import HandSimulation, SimConfig  # noqa: E402
from test_simulation import StagesOneByOne  # noqa: E402


def main() -> int:
    """Build and step each variant once (numba compiles a kernel on its first call)."""
    for normal in ("solved", "per_contact"):
        one, parts = (HandSimulation(SimConfig(contact_normal=normal)) for _ in range(2))
        parts._path = StagesOneByOne(parts._path.records)
        try:
            for sim in (one, parts):
                sim.step()
            one.link_states()
        finally:
            one.close()
            parts.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
