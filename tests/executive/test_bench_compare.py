"""`executive bench compare`: paired statistics of two trees' benchmark records on hand-made piles whose
answers are known, and clear errors for records that cannot be compared."""

from __future__ import annotations

import gzip
import json

import pytest

from executive.bench.paired import bootstrap_ratio_ci, bootstrap_sum_ci, sign_test_p
from executive.cli import main


def _record(tree: str, seed: int, insecure: int, picks: int = 5, cleared: bool = True, objects: int = 4) -> dict:
    return {"tree": f"trees/{tree}", "seed": seed, "objects": objects, "cleared": cleared, "picks": picks,
            "insecure_picks": insecure}


def _write(path, records: list[dict]) -> str:
    path.mkdir(parents=True, exist_ok=True)
    (path / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    return str(path)


def _compare(capsys, *argv: str) -> dict:
    assert main(["bench", "compare", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_sign_test_matches_the_binomial_by_hand():
    assert sign_test_p(0, 0) == 1.0
    assert sign_test_p(5, 0) == pytest.approx(2 * 0.5**5)  # all five differing piles one way
    assert sign_test_p(1, 1) == 1.0
    assert sign_test_p(2, 8) == pytest.approx(2 * (1 + 10 + 45) / 1024)


def test_bootstrap_intervals_collapse_when_every_pile_is_alike_and_contain_the_estimate():
    assert bootstrap_ratio_ci([1] * 20, [4] * 20) == (0.25, 0.25)
    assert bootstrap_sum_ci([0] * 30) == (0.0, 0.0)
    lo, hi = bootstrap_ratio_ci([0] * 18 + [3, 2], [5] * 20)
    assert 0.0 <= lo < 5 / 100 < hi
    seeded = [bootstrap_ratio_ci([0] * 18 + [3, 2], [5] * 20, seed=7) for _ in range(2)]
    assert seeded[0] == seeded[1]


def test_two_runs_compared_pile_by_pile(tmp_path, capsys):
    # 10 common piles: the tree has 1 insecure pick more on 6 of them and 1 fewer on 1; pile 9 only the
    # baseline ran, so it is left out of the pair but counted in the baseline's own totals.
    base = [_record("base.xml", s, insecure=1 if s == 0 else 0, cleared=s != 3) for s in range(10)]
    base.append(_record("base.xml", 99, insecure=4))
    tree = [_record("new.xml", s, insecure=1 if 1 <= s <= 6 else 0, cleared=s not in (4, 5)) for s in range(10)]
    result = _compare(capsys, _write(tmp_path / "a", base), _write(tmp_path / "b", tree))
    assert result["trees"]["base.xml"]["piles"] == 11 and result["trees"]["base.xml"]["insecure_picks"] == 5
    (p,) = result["pairs"]
    assert (p["baseline"], p["tree"], p["piles"]) == ("base.xml", "new.xml", 10)
    assert p["insecure_picks_difference"] == 6 - 1
    assert (p["piles_with_more_insecure_picks"], p["piles_with_fewer_insecure_picks"]) == (6, 1)
    assert p["insecure_sign_test_p"] == pytest.approx(sign_test_p(6, 1))
    lo, hi = p["insecure_picks_difference_ci95"]
    assert lo <= 5 <= hi
    assert (p["cleared_only_by_tree"], p["cleared_only_by_baseline"]) == (1, 2)
    assert p["tree_on_these_piles"]["insecure_pick_rate"] == pytest.approx(6 / 50)
    assert p["baseline_on_these_piles"]["cleared_rate"] == pytest.approx(0.9)


def test_one_run_with_two_trees_and_the_same_tree_from_two_runs(tmp_path, capsys):
    both = [_record("a.xml", s, 0) for s in range(3)] + [_record("b.xml", s, 1) for s in range(3)]
    result = _compare(capsys, _write(tmp_path / "both", both))
    assert [p["tree"] for p in result["pairs"]] == ["b.xml"]
    assert result["pairs"][0]["insecure_picks_difference"] == 3
    flipped = _compare(capsys, str(tmp_path / "both"), "--baseline", "b.xml")
    assert flipped["pairs"][0]["tree"] == "a.xml" and flipped["pairs"][0]["insecure_picks_difference"] == -3
    assert main(["bench", "compare", str(tmp_path / "both"), "--baseline", "c.xml"]) == 2
    assert "--baseline: no tree 'c.xml' in these runs (they hold a.xml, b.xml)" in capsys.readouterr().err
    again = _compare(capsys, _write(tmp_path / "r1", both[:3]), _write(tmp_path / "r2", both[:3]))
    assert list(again["trees"]) == ["r1/a.xml", "r2/a.xml"]
    assert again["pairs"][0]["insecure_picks_difference"] == 0 and again["pairs"][0]["insecure_sign_test_p"] == 1.0


def test_runs_of_a_tree_on_other_piles_are_merged(tmp_path, capsys):
    first = [_record("a.xml", s, 0) for s in range(3)] + [_record("b.xml", s, 1) for s in range(3)]
    more = [_record("a.xml", s, 1) for s in range(3, 5)] + [_record("b.xml", s, 0) for s in range(3, 5)]
    result = _compare(capsys, _write(tmp_path / "first", first), _write(tmp_path / "more", more))
    assert list(result["trees"]) == ["a.xml", "b.xml"] and result["trees"]["a.xml"]["piles"] == 5
    (p,) = result["pairs"]
    assert p["piles"] == 5 and p["insecure_picks_difference"] == 3 - 2
    assert (p["piles_with_more_insecure_picks"], p["piles_with_fewer_insecure_picks"]) == (3, 2)


def test_gzipped_records_are_read_too(tmp_path, capsys):
    kept = tmp_path / "kept"
    kept.mkdir()
    lines = "".join(json.dumps(_record(t, s, int(t == "b.xml"))) + "\n" for t in ("a.xml", "b.xml") for s in range(2))
    (kept / "episodes.jsonl.gz").write_bytes(gzip.compress(lines.encode()))
    assert _compare(capsys, str(kept))["pairs"][0]["insecure_picks_difference"] == 2
    (kept / "episodes.jsonl.gz").write_bytes(b"not gzip")
    assert main(["bench", "compare", str(kept)]) == 2
    assert "episodes.jsonl.gz: cannot read the records" in capsys.readouterr().err


def test_text_output_names_both_trees(tmp_path, capsys):
    a = _write(tmp_path / "a", [_record("base.xml", s, 0) for s in range(4)])
    b = _write(tmp_path / "b", [_record("new.xml", s, 1) for s in range(4)])
    assert main(["bench", "compare", a, b]) == 0
    out = capsys.readouterr().out
    assert "new.xml against base.xml on 4 common piles: insecure picks +4" in out


def test_the_plot_draws_each_tree_against_the_pile_size(tmp_path, capsys):
    a = _write(tmp_path / "a", [_record("base.xml", s, 0, objects=3 + s % 2) for s in range(4)])
    b = _write(tmp_path / "b", [_record("new.xml", s, 1, objects=3 + s % 2) for s in range(4)])
    plot = tmp_path / "by-size.png"
    assert main(["bench", "compare", a, b, "--plot", str(plot)]) == 0
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and plot.stat().st_size > 10_000
    assert main(["bench", "compare", a, b, "--plot", str(tmp_path / "by-size.pdf")]) == 2
    assert "expected a .png" in capsys.readouterr().err


@pytest.mark.parametrize(
    "contents, message",
    [
        ('{"tree": "t.xml", "seed": 1}\n', "jsonl:1: the record has no objects, cleared, picks, insecure_picks"),
        (json.dumps(_record("x.xml", 0, 0)) + "\n{not json\n", "episodes.jsonl:2: not a JSON record"),
        ("\n", "no episode records"),
        (json.dumps({**_record("x.xml", 0, 0), "picks": "5"}) + "\n", "jsonl:1: picks must be a count"),
        (b"\xff\xfe", "cannot read the records"),
    ],
)
def test_bad_records_name_the_file_and_line(tmp_path, capsys, contents, message):
    bad = tmp_path / "bad"
    bad.mkdir()
    if isinstance(contents, bytes):
        (bad / "episodes.jsonl").write_bytes(contents)
    else:
        (bad / "episodes.jsonl").write_text(contents)
    good = _write(tmp_path / "good", [_record("y.xml", 0, 0)])
    assert main(["bench", "compare", good, str(bad)]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(
    "second, message",
    [
        ([_record("b.xml", 50, 0)], "ran no pile in common"),
        ([_record("b.xml", 0, 0, objects=5)], "pile 0: 4 objects for a.xml, 5 for b.xml: not the same piles"),
    ],
)
def test_runs_that_are_not_on_the_same_piles_are_refused(tmp_path, capsys, second, message):
    a = _write(tmp_path / "a", [_record("a.xml", 0, 0)])
    b = _write(tmp_path / "b", second)
    assert main(["bench", "compare", a, b]) == 2
    assert message in capsys.readouterr().err


def test_a_missing_run_and_a_single_tree_are_refused(tmp_path, capsys):
    assert main(["bench", "compare", str(tmp_path / "nowhere"), str(tmp_path)]) == 2
    assert "nowhere: no episodes.jsonl" in capsys.readouterr().err
    only = _write(tmp_path / "only", [_record("a.xml", 0, 0)])
    assert main(["bench", "compare", only]) == 2
    assert "one tree only (a.xml); compare needs two" in capsys.readouterr().err


def test_runs_under_other_package_versions_are_named(tmp_path, capsys):
    def under(numpy: str, revision: str, record: dict) -> dict:
        env = {"python": "3.11.2", "package.opencv-python-headless": "5.1.0.95", "git_revision": revision}
        return {**record, "environment": {**env, "package.numpy": numpy}}

    a = _write(tmp_path / "a", [under("2.4.6", "aaa", _record("base.xml", s, 0)) for s in range(4)])
    b = _write(tmp_path / "b", [under("2.4.6", "bbb", _record("new.xml", s, 0)) for s in range(4)])
    c = _write(tmp_path / "c", [under("1.26.4", "aaa", _record("other.xml", s, 0)) for s in range(4)])
    d = _write(tmp_path / "d", [_record("old.xml", s, 0) for s in range(4)])  # from before records named it
    pairs = {p["tree"]: p["environment_differences"] for p in _compare(capsys, a, b, c, d)["pairs"]}
    assert pairs["new.xml"] == {}  # the git revision differs, which is what a comparison is for
    assert pairs["other.xml"] == {"package.numpy": ["2.4.6", "1.26.4"]}
    assert pairs["old.xml"]["package.numpy"] == ["2.4.6", "unrecorded"] and "python" in pairs["old.xml"]
    assert main(["bench", "compare", a, c]) == 0
    assert "note: the two ran under other versions (numpy 2.4.6 → 1.26.4)" in capsys.readouterr().out
    assert main(["bench", "compare", d, a]) == 0
    assert "note: old.xml's records name no packages or processor" in capsys.readouterr().out
