"""Someone else's scenario file: its name never becomes a path outside the output folder, and a
file that is not text, not TOML or not XML is a one-line ScenarioError naming the file."""

import os
import re
from pathlib import Path

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from swerve.cli import app
from swerve.errors import ScenarioError
from swerve.scenarios.names import MAX_NAME_CHARS, safe_name
from swerve.scenarios.schema import Scenario

runner = CliRunner()
BINARY = bytes(range(256)) * 4  # invalid UTF-8 from byte 0x80 on, NUL bytes too
PNG = b"\x89PNG\r\n\x1a\n" + bytes(range(128, 256)) * 8  # invalid UTF-8, no NUL


def _sc(name):
    return {"scenario": {"name": name}, "obstacle": [{}]}


def _toml(tmp_path, name: str) -> Path:
    p = tmp_path / "sc.toml"
    p.write_text(f'[scenario]\nname = "{name}"\n\n[[obstacle]]\nx_m = 30.0\n')
    return p


# names ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["../../etc/x", "/etc/passwd", "a/b", "..\\..\\x", "C:\\x",
                                  ".", "..", "x\x00y", "tab\there", "line\nbreak", "esc\x1b[2J",
                                  "del\x7f"])
def test_path_like_or_control_names_are_refused_naming_the_key(name):
    with pytest.raises(ScenarioError) as ei:
        Scenario.from_dict(_sc(name))
    msg = str(ei.value)
    assert "scenario.name: must be a plain name" in msg
    assert "Value error" not in msg and "\n" not in msg


def test_the_refusal_quotes_the_name(tmp_path):
    with pytest.raises(ScenarioError) as ei:
        Scenario.from_toml(_toml(tmp_path, "../../etc/x"))
    assert str(ei.value) == (f"{tmp_path / 'sc.toml'}: scenario.name: must be a plain name, "
                             f"not a path (got '../../etc/x')")


@pytest.mark.parametrize("name", ["paper scenario 1", "Überholen auf der A9", "x..y", ".hidden",
                                  "a-b_c.d", "日本"])
def test_plain_names_stay_valid(name):
    assert Scenario.from_dict(_sc(name)).scenario.name == name


@pytest.mark.parametrize("name,safe", [
    ("paper scenario 1", "paper_scenario_1"),
    ("paper-scenario-1", "paper-scenario-1"),
    ("  spaced  out  ", "spaced_out_"),
    ("Überholen auf der A9", "berholen_auf_der_A9"),
    ("../../etc/x", "etc_x"),
    (".hidden", "hidden"),
    ("x..y", "x..y"),
    ("a\\b", "a_b"),
    ("x" * 300, "x" * MAX_NAME_CHARS),
])
def test_safe_name(name, safe):
    assert safe_name(name) == safe


@pytest.mark.parametrize("name", ["", ".", "..", "/", "///", "._._", "日本", " ", "\x00"])
def test_safe_name_refuses_a_name_with_nothing_usable(name):
    with pytest.raises(ScenarioError, match=r"^scenario\.name: "):
        safe_name(name)


@settings(max_examples=500, deadline=None)
@given(st.text())
@example("../../etc/x")
@example("..")
@example("." * 200 + "a")
@example("_" * 150 + "a" * 150)
def test_safe_name_is_one_component_inside_the_output_folder(name):
    try:
        out = safe_name(name)
    except ScenarioError as e:
        assert str(e).startswith("scenario.name: ")
        return
    assert out and len(out) <= MAX_NAME_CHARS
    assert re.fullmatch(r"[A-Za-z0-9._-]+", out)
    assert not out.startswith(".") and out not in (".", "..")
    assert os.sep not in out and "/" not in out and "\\" not in out
    assert (Path("out") / out).parent == Path("out")
    assert (Path("out") / out).name == out


# files that are not scenario files -------------------------------------------------------
@pytest.mark.parametrize("data", [BINARY, PNG], ids=["binary", "png"])
def test_a_binary_toml_is_not_a_text_file(tmp_path, data):
    p = tmp_path / "binary.toml"
    p.write_bytes(data)
    with pytest.raises(ScenarioError) as ei:
        Scenario.from_toml(p)
    msg = str(ei.value)
    assert msg.startswith(f"{p}: not a text file (") and "\n" not in msg


def test_a_directory_or_unreadable_file_names_the_file(tmp_path, monkeypatch):
    d = tmp_path / "dir.toml"
    d.mkdir()
    with pytest.raises(ScenarioError, match=re.escape(f"{d}: a directory")):
        Scenario.from_toml(d)
    p = _toml(tmp_path, "ok")
    assert Scenario.from_toml(p).scenario.name == "ok"

    def denied(self, *a, **k):
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "open", denied)  # chmod 000 does not stop root
    with pytest.raises(ScenarioError) as ei:
        Scenario.from_toml(p)
    assert str(ei.value) == f"{p}: cannot read the scenario file (PermissionError: " \
                            f"Permission denied)"


def test_a_utf8_bom_is_fine(tmp_path):
    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf" + b'[scenario]\nname = "bom"\n[[obstacle]]\n')
    assert Scenario.from_toml(p).scenario.name == "bom"


@pytest.mark.parametrize("data,why", [
    (b"", "empty file"),
    (b"\n  \n", "not XML"),
    (BINARY, "not XML"),
    (PNG, "not XML"),
    (b'[scenario]\nname = "x"\n\n[[obstacle]]\n', "not XML"),
    (b"<?xml version='1.0'?>\n<svg><g/></svg>", "root element <svg>, expected <commonRoad>"),
    (b"<?xml version='1.0'?>\n<commonRoad", "not XML"),
], ids=["empty", "blank", "binary", "png", "toml", "other-xml", "truncated"])
def test_a_file_that_is_not_commonroad_xml(tmp_path, data, why):
    pytest.importorskip("commonroad")
    from swerve.scenarios.commonroad_import import read_commonroad

    p = tmp_path / "scenario.xml"
    p.write_bytes(data)
    with pytest.raises(ScenarioError) as ei:
        read_commonroad(p)
    msg = str(ei.value)
    assert msg.startswith(f"{p}: not a CommonRoad XML file (") and why in msg
    assert "\n" not in msg


def test_a_directory_is_not_a_commonroad_file(tmp_path):
    pytest.importorskip("commonroad")
    from swerve.scenarios.commonroad_import import read_commonroad

    d = tmp_path / "dir.xml"
    d.mkdir()
    with pytest.raises(ScenarioError, match=re.escape(f"{d}: a directory")):
        read_commonroad(d)


# the command line ------------------------------------------------------------------------------
def _one_error_line(res) -> str:
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1, res.output
    assert lines[0].startswith("error: ")
    return lines[0]


def test_cli_run_of_a_binary_toml_exits_2_naming_the_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    p = tmp_path / "binary.toml"
    p.write_bytes(BINARY)
    res = runner.invoke(app, ["run", str(p)])
    assert res.exit_code == 2, res.output
    line = _one_error_line(res)
    assert f"{p}: not a text file" in line
    assert not (tmp_path / "out").exists()


def test_cli_run_of_a_path_like_name_exits_2_and_writes_nothing(tmp_path, monkeypatch):
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    p = _toml(work, "../../etc/x")
    res = runner.invoke(app, ["run", str(p)])
    assert res.exit_code == 2, res.output
    assert "scenario.name: must be a plain name" in _one_error_line(res)
    assert sorted(x.name for x in tmp_path.rglob("*")) == ["a", "b", "sc.toml"]


def test_cli_run_of_a_non_xml_commonroad_file_exits_2(tmp_path, monkeypatch):
    pytest.importorskip("commonroad")
    monkeypatch.chdir(tmp_path)
    p = tmp_path / "junk.xml"
    p.write_bytes(BINARY)
    res = runner.invoke(app, ["run", str(p)])
    assert res.exit_code == 2, res.output
    assert "not a CommonRoad XML file" in _one_error_line(res)
