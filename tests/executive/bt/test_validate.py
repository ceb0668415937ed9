"""Broken tree files: each gives exactly the problems its `<!-- expect LINE: text -->` comments list."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from executive.bt import TreeFileError, load_tree, validate_file

from .scripted import FakeClock, test_registry, write

BROKEN = Path(__file__).parent / "broken"
_EXPECT = re.compile(r"<!-- expect (\d+): (.*?) -->")


def _expected(path: Path) -> list[tuple[int, str]]:
    return [(int(line), text) for line, text in _EXPECT.findall(path.read_text())]


def test_there_are_at_least_ten_broken_files():
    assert len(list(BROKEN.glob("*.xml"))) >= 10


@pytest.mark.parametrize("path", sorted(BROKEN.glob("*.xml")), ids=lambda p: p.stem)
def test_broken_file_gives_exactly_its_expected_problems(path):
    expected = _expected(path)
    assert expected, f"{path.name} declares no expectation"
    problems = validate_file(str(path), test_registry())
    found = [(p.line, p.message) for p in problems]
    assert len(found) == len(expected), "\n".join(map(str, problems))
    for (line, message), (want_line, want_text) in zip(sorted(found), sorted(expected), strict=True):
        assert line == want_line and want_text in message, f"got {line}: {message}\nwant {want_line}: {want_text}"
    for p in problems:
        assert p.file == str(path) and str(p).startswith(f"{path}:{p.line}: ")


def test_problems_in_included_files_name_that_file(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "pick.xml").write_text(
        '<root BTCPP_format="4">\n<BehaviorTree ID="Pick">\n  <Sleep msec="soon"/>\n</BehaviorTree>\n</root>\n')
    main = write(tmp_path, '<include path="sub/pick.xml"/>\n'
                           '<BehaviorTree ID="Main"><SubTree ID="Pick"/></BehaviorTree>')
    (problem,) = validate_file(str(main), test_registry())
    assert problem.file == str(tmp_path / "sub" / "pick.xml") and problem.line == 3
    assert "expected an integer, got 'soon'" in problem.message


def test_missing_file_and_load_tree_raise_with_every_problem(tmp_path):
    (problem,) = validate_file(str(tmp_path / "absent.xml"), test_registry())
    assert problem.line == 0 and "cannot read the file" in problem.message
    with pytest.raises(TreeFileError) as err:
        load_tree(str(BROKEN / "wrong_children.xml"), test_registry(), None, FakeClock())
    assert len(err.value.problems) == 4
    assert str(err.value).startswith(f"{BROKEN / 'wrong_children.xml'}:4: Inverter needs exactly 1 child")
    assert "(and 3 more problems)" in str(err.value)


def test_a_valid_file_has_no_problems(tmp_path):
    path = write(tmp_path, """
      <Sequence>
        <MakeThing thing="{t}"/>
        <Parallel success_count="1"><UseThing thing="{t}"/><Sleep msec="5"/></Parallel>
      </Sequence>""")
    assert validate_file(str(path), test_registry()) == []
