"""The GLSL preprocessor, without a GPU."""
import pytest

from hrtgl.errors import HrtglError
from hrtgl.shaders import Source, shader_dir


def write(tmp_path, name, text):
    (tmp_path / name).write_text(text)


def test_version_first_then_defines_and_line(tmp_path):
    write(tmp_path, "a.frag", "#version 430\n// comment kept\nvoid main() {}\n")
    src = Source("a.frag", {"FOO": 3, "BAR": 1.5, "FLAG": True}, root=tmp_path)
    lines = src.text.splitlines()
    assert lines[0] == "#version 430"
    assert lines[1:4] == ["#define BAR 1.5", "#define FLAG 1", "#define FOO 3"]
    assert lines[4] == "#line 2 0"
    assert "// comment kept" in lines


def test_include_once_and_line_numbers(tmp_path):
    write(tmp_path, "common_a.glsl", "float a() { return 1.0; }\n")
    write(tmp_path, "common_b.glsl", '#include "common_a.glsl"\nfloat b() { return a(); }\n')
    write(tmp_path, "m.frag", '#version 430\n#include "common_a.glsl"\n#include "common_b.glsl"\nvoid main() {}\n')
    src = Source("m.frag", root=tmp_path)
    assert src.text.count("float a()") == 1
    assert src.files == ["m.frag", "common_a.glsl", "common_b.glsl"]
    lines = src.text.splitlines()
    # after each include the directive returns to the including file's next line
    assert "#line 3 0" in lines and "#line 4 0" in lines
    assert src.annotate("0:3(5): error: x") == "m.frag:3(5): error: x"
    assert src.annotate("ERROR: 2:2: 'a' undeclared") == "ERROR: common_b.glsl:2: 'a' undeclared"


def test_include_cycle_is_an_error(tmp_path):
    write(tmp_path, "x.glsl", '#include "y.glsl"\n')
    write(tmp_path, "y.glsl", '#include "x.glsl"\n')
    write(tmp_path, "m.frag", '#version 430\n#include "x.glsl"\n')
    with pytest.raises(HrtglError, match="include cycle: m.frag -> x.glsl -> y.glsl -> x.glsl"):
        Source("m.frag", root=tmp_path)


def test_missing_include_and_version(tmp_path):
    write(tmp_path, "m.frag", '#version 430\n#include "nope.glsl"\n')
    with pytest.raises(HrtglError, match="nope.glsl"):
        Source("m.frag", root=tmp_path)
    write(tmp_path, "n.frag", "void main() {}\n")
    with pytest.raises(HrtglError, match="#version must be on line 1"):
        Source("n.frag", root=tmp_path)


def test_no_substring_replacement(tmp_path):
    write(tmp_path, "m.frag", "#version 430\nint FOOBAR = 1;\n")
    src = Source("m.frag", {"FOO": 2}, root=tmp_path)
    assert "int FOOBAR = 1;" in src.text


def test_every_shipped_shader_preprocesses():
    for path in shader_dir().iterdir():
        if path.suffix in (".vert", ".frag", ".comp"):
            text = Source(path.name, {"N_REFS": 4}).text
            assert text.startswith("#version 430")
