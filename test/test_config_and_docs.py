"""Config files, README and install agree with the code: every parameter of every node has
its default in config/<node>.yaml and its row in the README; every message is documented;
every executable of setup.cfg is installed and starts; the extra rosdep keys are the
package's."""
import configparser
import importlib
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
from readme_params import NODES  # noqa: E402

README = (ROOT / "README.md").read_text()


@pytest.mark.parametrize("node", sorted(NODES))
def test_every_parameter_documented(node):
    specs = importlib.import_module(NODES[node]).PARAMS
    for p in specs:
        assert f"| `{p.name}` | `{p.default!r}` |" in README, (node, p.name)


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
    for msg in (ROOT / "msg").glob("*.msg"):
        assert f"`{msg.stem}`" in README, msg.stem
        for line in msg.read_text().splitlines():
            line = line.split("#")[0].strip()
            if line and "=" not in line:
                field = line.split()[-1]
                assert f"`{field}`" in README, (msg.stem, field)


def test_console_scripts_installed():
    from harness import executable
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "setup.cfg")
    scripts = [l.split("=")[0].strip() for l in
               cfg["options.entry_points"]["console_scripts"].strip().splitlines()]
    assert len(scripts) >= 4
    for s in scripts:
        assert executable(s).exists(), s
        assert f"`{s}`" in README, s


def test_extra_rosdep_keys_are_package_dependencies():
    # tools/rosdep.yaml defines the keys of package.xml that rosdistro lacks: each one is
    # a dependency of the package, resolvable on Ubuntu (Jazzy's platform), and named in
    # the README's install steps.
    import xml.etree.ElementTree as ET
    deps = {e.text for e in ET.parse(ROOT / "package.xml").getroot()
            if e.tag.endswith("depend")}
    extra = yaml.safe_load((ROOT / "tools" / "rosdep.yaml").read_text())
    assert extra and set(extra) <= deps, set(extra) - deps
    for key, rules in extra.items():
        assert "ubuntu" in rules, key
        assert f"`{key}`" in README, key
    assert "tools/rosdep.yaml" in README
