# The two commands (and the benchmarks). Each creates or reuses .venv, builds the
# package with colcon and runs with localhost-only DDS discovery (tools/bootstrap.sh).
BOOT := tools/bootstrap.sh
OUT ?= out/demo

.PHONY: demo test bench build clean

demo:
	$(BOOT) python -m emg_hand_sim.system.demo --out $(OUT)

test:
	$(BOOT) python -m pytest

bench:
	$(BOOT) bash bench/run_all.sh

build:
	$(BOOT) true

clean:
	rm -rf build install log out
