# The two commands (and the benchmarks). Each creates or reuses the virtual environment in
# ~/.cache/myo_hand/, builds the package with colcon and runs with localhost-only DDS
# discovery (tools/bootstrap.sh).
BOOT := tools/bootstrap.sh
OUT ?= out/demo
WARM := python tools/warm_up.py > /dev/null

.PHONY: demo test faults bench eval tasks headlines adaptation build clean

demo:
	$(BOOT) python -m emg_hand_sim.system.demo --out $(OUT)

# The reference environment (LibEMG) is set up before the tests enter their network
# namespace (tools/netns.sh), which has no route to the package registries; meanwhile
# numba compiles the source tree's simulator kernels that the tests call
# (tools/warm_up.py; the build compiled the installed copy's).
test:
	$(BOOT) sh -c 'tools/ref_env.sh > /dev/null & ref=$$!; $(WARM) || exit 1; \
	  wait $$ref || exit 1; exec tools/netns.sh python -m pytest -m "not slow"'

# The fault suite: every fault injected for real (malformed input, bad files, kill -9 and
# restarts of the graph's nodes); a table and, last, faults_survived: N/M. A test file
# that fails to import counts as a fault not survived, and the rest run.
faults:
	$(BOOT) tools/netns.sh python -m pytest -m faults --continue-on-collection-errors

bench:
	$(BOOT) bash bench/run_all.sh

# The default grasp suite on a local Ray instance (inside a network namespace with only
# loopback up: Ray's processes talk over the machine's address otherwise).
EVAL_OUT ?= out/eval
eval:
	$(BOOT) tools/netns.sh python -m emg_hand_sim.evaluation.cli config/eval_grasps.yaml --out $(EVAL_OUT)

# The tasks a person does (docs/evaluation.md): pick and place from the table and the Box
# and Block Test, one suite on Ray in the network namespace.
TASKS_OUT ?= out/tasks
tasks:
	$(BOOT) tools/netns.sh python -m emg_hand_sim.evaluation.cli config/eval_tasks.yaml \
	  --out $(TASKS_OUT)

# The README's headline results regenerated and compared: the grasp suites' successes
# (tools/check_headlines.py, on Ray in a network namespace) and the re-calibration goals.
headlines:
	$(BOOT) sh -c 'tools/netns.sh python tools/check_headlines.py && python tools/adaptation_table.py'

# The re-calibration table over the whole turn of the ring (docs/classifier.md): exits 1
# if a goal is missed.
adaptation:
	$(BOOT) python tools/adaptation_table.py

build:
	$(BOOT) true

clean:
	rm -rf build install log out
