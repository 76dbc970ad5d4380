"""Reading start-up files (emg_hand_sim.common.files) and the paths nodes write
(emg_hand_sim.common.paths.output_path): each fault one line naming the file."""
import os

import pytest

from emg_hand_sim.common.files import FileFault, load_yaml, read_text
from emg_hand_sim.common.params import ParameterError
from emg_hand_sim.common.paths import output_path


def test_text_that_is_not_utf8_is_named_with_its_byte_and_line(tmp_path):
    f = tmp_path / "grasps.yaml"
    f.write_bytes(b"a: 1\nb: caf\xe9\n")
    with pytest.raises(FileFault) as exc:
        read_text(f, "grasp library")
    said = str(exc.value)
    assert said == f"grasp library {f} is not UTF-8 text (byte 0xe9 at line 2)"


@pytest.mark.parametrize("text, where", [("a: [1, 2\n", "at line 2, column 1"),
                                         ("a: 1\n b: 2\n", "at line 2, column 3"),
                                         ("a: !!python/object:os.system x\n", "at line 1")])
def test_a_yaml_error_is_one_line_with_its_place(tmp_path, text, where):
    f = tmp_path / "s.yaml"
    f.write_text(text)
    with pytest.raises(FileFault) as exc:
        load_yaml(f, "scenario")
    said = str(exc.value)
    assert "\n" not in said and said.startswith(f"scenario {f} is not YAML: ") and where in said


def test_a_missing_file_and_a_folder_are_one_line(tmp_path):
    with pytest.raises(FileFault, match="cannot read model file .*No such file"):
        read_text(tmp_path / "none.json", "model file")
    with pytest.raises(FileFault, match="Is a directory"):
        read_text(tmp_path, "model file")


def test_an_absolute_output_is_the_users_choice_and_a_relative_one_stays_inside(
        tmp_path, monkeypatch):
    work = tmp_path / "work"
    (work / "sub").mkdir(parents=True)
    (work / "out_link").symlink_to(tmp_path)
    monkeypatch.chdir(work)
    assert output_path(str(tmp_path / "elsewhere"), "output") == tmp_path / "elsewhere"
    assert output_path("sub/../bag", "output") == work.resolve() / "sub/../bag"
    for escape in ("../bag", "sub/../../bag", "out_link/bag"):
        with pytest.raises(ParameterError, match="parameter 'output' = .* leads out of"):
            output_path(escape, "output")
    assert not os.path.lexists(tmp_path / "bag")
