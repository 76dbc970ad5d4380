"""Config files, docs and install agree with the code: every parameter of every node has
its default in config/<node>.yaml and its row in docs/parameters.md (generated); every
message field is documented; the controller's tables are the state machine's; the
README's topic table gives each topic's QoS profile; every executable of setup.cfg is
installed, starts and is named in the README; the extra rosdep keys are the package's;
the README stays an entry point."""
import configparser
import importlib
import re
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
from docs_params import NODES, text as parameters_text  # noqa: E402
import docs_states  # noqa: E402

README = (ROOT / "README.md").read_text()
DOCS = ROOT / "docs"


def test_parameters_doc_is_generated_from_the_code():
    assert (DOCS / "parameters.md").read_text() == parameters_text(), \
        "docs/parameters.md is stale: run tools/docs_params.py"


# emg_replay and bag_recorder need a path to run, so they ship no parameter file.
@pytest.mark.parametrize("node", sorted(set(NODES) - {"emg_replay", "bag_recorder"}))
def test_config_file_matches_defaults(node):
    f = ROOT / "config" / f"{node}.yaml"
    values = yaml.safe_load(f.read_text())[node]["ros__parameters"]
    specs = {p.name: p for p in importlib.import_module(NODES[node]).PARAMS}
    assert set(values) == set(specs), set(values) ^ set(specs)
    for name, v in values.items():
        assert v == specs[name].default, (node, name, v, specs[name].default)


def test_every_message_documented():
    doc = (DOCS / "messages.md").read_text()
    for msg in (ROOT / "msg").glob("*.msg"):
        assert f"`{msg.stem}`" in doc, msg.stem
        assert f"[`{msg.stem}`](msg/{msg.stem}.msg)" in README, msg.stem
        for line in msg.read_text().splitlines():
            line = line.split("#")[0].strip()
            if line and "=" not in line:
                field = line.split()[-1]
                assert f"`{field}`" in doc, (msg.stem, field)


def test_controller_doc_holds_the_state_machines_tables():
    doc = (DOCS / "controller.md").read_text()
    for part in (docs_states.transition_table(), docs_states.reasons_table(),
                 docs_states.diagram()):
        assert part in doc, "docs/controller.md is stale: run tools/docs_states.py"


def _qos_text(profile) -> str:
    from rclpy.qos import DurabilityPolicy
    durability = "transient local" if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL \
        else "volatile"
    return f"reliable, keep last {profile.depth}, {durability}"


def test_readme_topic_table_gives_each_topics_profile():
    from emg_hand_sim.common.qos import TOPIC_QOS
    rows = dict(re.findall(r"^\| `/([^`]+)` \|.*\| ([^|]+) \|$", README, flags=re.M))
    assert set(rows) == set(TOPIC_QOS), set(rows) ^ set(TOPIC_QOS)
    for topic, profile in TOPIC_QOS.items():
        assert rows[topic].strip() == _qos_text(profile), topic


def test_console_scripts_installed():
    from harness import executable
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "setup.cfg")
    scripts = [line.split("=")[0].strip() for line in
               cfg["options.entry_points"]["console_scripts"].strip().splitlines()]
    assert len(scripts) >= 4
    for s in scripts:
        assert executable(s).exists(), s
        assert f"`{s}`" in README, s


def test_extra_rosdep_keys_are_package_dependencies():
    # tools/rosdep.yaml defines the keys of package.xml that rosdistro lacks: each one is
    # a dependency of the package, resolvable on Ubuntu (Jazzy's platform), and named in
    # the install steps.
    import xml.etree.ElementTree as ET
    doc = (DOCS / "running.md").read_text()
    deps = {e.text for e in ET.parse(ROOT / "package.xml").getroot()
            if e.tag.endswith("depend")}
    extra = yaml.safe_load((ROOT / "tools" / "rosdep.yaml").read_text())
    assert extra and set(extra) <= deps, set(extra) - deps
    for key, rules in extra.items():
        assert "ubuntu" in rules, key
        assert f"`{key}`" in doc, key
    assert "tools/rosdep.yaml" in README and "tools/rosdep.yaml" in doc


#: Phrases that tell history, which belongs in CHANGELOG.rst, not in what says what is.
HISTORY = re.compile(r"(?<![\w/])#\d|\b(?:we|was|were|I) tried\b|\btried (?:and|but|first)\b"
                     r"|\bearlier sessions?\b|\bmeasured and "
                     r"dropped\b|\b\d+ then, \d+ now\b|\bhad taken\b|\bbefore the \w+ "
                     r"(?:was|were) made\b|\(before, ", re.IGNORECASE)


def test_docs_config_and_messages_say_what_is():
    texts = {p: p.read_text() for p in [*DOCS.glob("*.md"), *(ROOT / "msg").glob("*.msg")]}
    for p in (ROOT / "config").glob("*.yaml"):     # a config file's header comment
        head = p.read_text().split("\n")
        texts[p] = "\n".join(line for line in head[:next(
            (i for i, line in enumerate(head) if not line.startswith("#")), len(head))])
    told = {str(p.relative_to(ROOT)): m.group(0) for p, text in texts.items()
            for m in [HISTORY.search(text)] if m}
    assert not told, f"history belongs in CHANGELOG.rst: {told}"


def test_readme_is_an_entry_point():
    lines = README.splitlines()
    assert len(lines) <= 250, len(lines)
    assert not HISTORY.search(README), "history belongs in CHANGELOG.rst"
    for link in re.findall(r"\]\(((?:docs|msg)/[^)#]+)", README):
        assert (ROOT / link).exists(), link


def test_the_readmes_layout_names_every_module():
    block = README.split("## Layout", 1)[1].split("```", 2)[1]
    words = set(re.findall(r"[A-Za-z_]\w*", block))
    packages = ("emg_hand_sim", "emg_classifier", "grasp_controller")
    missing = [str(f.relative_to(ROOT)) for package in packages
               for f in sorted((ROOT / package).rglob("*.py"))
               if f.stem != "__init__" and f.stem not in words]
    assert not missing, f"the README's Layout omits {missing}"
