"""`executive bench compare RUN RUN…`: are two trees' safety numbers on the same piles really different?

Reads the per-episode records that `executive bench unstack --out DIR` writes (DIR/episodes.jsonl), one
or more trees per run (a tree's runs on other piles are merged into one), and compares every tree with
the first one found (the baseline; `--baseline` picks another) on the piles both ran: per tree, 95 %
intervals of the insecure-pick rate and the cleared rate with whole piles resampled; per pair, the
difference in insecure picks pile by pile, its interval, and exact sign tests (insecure picks; piles
cleared by one tree only), and the packages and processor, where the two runs' records name different
ones (a pile can run differently for that alone). No episode is run. With --plot FILE.png, each tree's
cleared rate and insecure picks against the pile size too.
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path

from executive.bench.paired import bootstrap_ratio_ci, bootstrap_sum_ci, sign_test_p
from executive.errors import UsageError

RECORDS = "episodes.jsonl"
FIELDS = ("tree", "seed", "objects", "cleared", "picks", "insecure_picks")
COUNTS = ("seed", "objects", "picks", "insecure_picks")
UNRECORDED = "unrecorded"  # what records from before the thirty-fifth session say of their environment


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "compare", help="paired statistics of `bench unstack --out` runs on the same piles (no episode is run)"
    )
    p.add_argument("runs", nargs="+", help=f"directories written by `bench unstack --out` (or their {RECORDS})")
    p.add_argument("--baseline", default="", help="the tree the others are compared with, by its label "
                   "(the tree file's name; default: the first found)")
    p.add_argument("--seed", type=int, default=0, help="seed of the bootstrap resampling")
    p.add_argument("--json", action="store_true")
    p.add_argument("--plot", default="", metavar="FILE.png",
                   help="also draw each tree's cleared rate and insecure picks against the pile size (PNG)")
    p.set_defaults(func=run)


def load_series(paths: list[str]) -> dict[str, dict[int, dict]]:
    """{label: {seed: record}} for every tree in the runs, in the order found. A label is the tree file's
    name; runs of one tree on other piles are merged, runs of it on the same piles are kept apart as
    RUN/name. UsageError names the file and line."""
    found: list[tuple[str, str, dict[int, dict]]] = []
    for path in paths:
        file = _records_file(Path(path))
        try:
            data = file.read_bytes()
            lines = (gzip.decompress(data) if file.suffix == ".gz" else data).decode().splitlines()
        except (OSError, EOFError, UnicodeDecodeError) as e:
            raise UsageError(f"{file}: cannot read the records ({e})") from None
        by_tree: dict[str, dict[int, dict]] = {}
        for n, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                r = json.loads(line)
            except json.JSONDecodeError as e:
                raise UsageError(f"{file}:{n}: not a JSON record ({e.msg})") from None
            missing = [k for k in FIELDS if not isinstance(r, dict) or k not in r]
            if missing:
                raise UsageError(f"{file}:{n}: the record has no {', '.join(missing)}")
            for k in COUNTS:
                if not isinstance(r[k], int) or isinstance(r[k], bool) or r[k] < 0:
                    raise UsageError(f"{file}:{n}: {k} must be a count (an integer ≥ 0), got {r[k]!r}")
            by_tree.setdefault(Path(r["tree"]).name, {})[r["seed"]] = r
        if not by_tree:
            raise UsageError(f"{file}: no episode records")
        found += [(path, tree, episodes) for tree, episodes in by_tree.items()]
    return _label_series(found, paths)


def _label_series(found: list[tuple[str, str, dict[int, dict]]], paths: list[str]) -> dict[str, dict[int, dict]]:
    """One series per tree, merged over runs on other piles (more piles of the same tree); where two runs
    ran a tree on a pile in common they are separate series, labelled RUN/name (a re-run after a change)."""
    by_name: dict[str, list[tuple[str, dict[int, dict]]]] = {}
    for path, tree, episodes in found:
        by_name.setdefault(tree, []).append((path, episodes))
    series: dict[str, dict[int, dict]] = {}
    for tree, runs in by_name.items():
        seeds = [s for _, episodes in runs for s in episodes]
        if len(seeds) == len(set(seeds)):
            series[tree] = {s: r for _, episodes in runs for s, r in episodes.items()}
            continue
        for path, episodes in runs:
            label = f"{Path(path).name}/{tree}"
            if label in series:
                raise UsageError(f"{path}: {tree} is given twice")
            series[label] = episodes
    if len(series) < 2:
        raise UsageError(f"{', '.join(paths)}: one tree only ({next(iter(series))}); compare needs two")
    return series


def _records_file(path: Path) -> Path:
    """The records of a run: DIR/episodes.jsonl (or .jsonl.gz, as kept in docs/results), or the file given."""
    if path.is_dir():
        for name in (RECORDS, RECORDS + ".gz"):
            if (path / name).is_file():
                return path / name
    elif path.is_file():
        return path
    raise UsageError(f"{path}: no {RECORDS} (expected a directory written by `executive bench unstack --out`)")


def summarize(episodes: list[dict], seed: int) -> dict:
    """One tree's totals with pile-resampled 95 % intervals."""
    picks = [r["picks"] for r in episodes]
    insecure = [r["insecure_picks"] for r in episodes]
    cleared = [float(bool(r["cleared"])) for r in episodes]
    total_picks, total_insecure = sum(picks), sum(insecure)
    return {
        "piles": len(episodes),
        "cleared": int(sum(cleared)),
        "cleared_rate": sum(cleared) / len(episodes),
        "cleared_rate_ci95": bootstrap_ratio_ci(cleared, [1.0] * len(episodes), seed),
        "picks": total_picks,
        "insecure_picks": total_insecure,
        "insecure_pick_rate": total_insecure / total_picks if total_picks else 0.0,
        "insecure_pick_rate_ci95": bootstrap_ratio_ci(insecure, picks, seed),
    }


def paired(baseline: dict[int, dict], tree: dict[int, dict], labels: tuple[str, str], seed: int) -> dict:
    """tree against baseline on the piles both ran. UsageError when they share no pile, or when a seed
    holds a different number of objects in each (not the same piles: another --objects)."""
    seeds = sorted(set(baseline) & set(tree))
    if not seeds:
        raise UsageError(f"{labels[0]} and {labels[1]} ran no pile in common (compare their --seed and --scenes)")
    for s in seeds:
        if baseline[s]["objects"] != tree[s]["objects"]:
            raise UsageError(
                f"pile {s}: {baseline[s]['objects']} objects for {labels[0]}, {tree[s]['objects']} for {labels[1]}: "
                "not the same piles (another --objects?)"
            )
    diff = [tree[s]["insecure_picks"] - baseline[s]["insecure_picks"] for s in seeds]
    more, fewer = sum(d > 0 for d in diff), sum(d < 0 for d in diff)
    only_tree = sum(bool(tree[s]["cleared"]) and not baseline[s]["cleared"] for s in seeds)
    only_base = sum(bool(baseline[s]["cleared"]) and not tree[s]["cleared"] for s in seeds)
    return {
        "baseline": labels[0],
        "tree": labels[1],
        "piles": len(seeds),
        "baseline_on_these_piles": summarize([baseline[s] for s in seeds], seed),
        "tree_on_these_piles": summarize([tree[s] for s in seeds], seed),
        "insecure_picks_difference": sum(diff),
        "insecure_picks_difference_ci95": bootstrap_sum_ci(diff, seed),
        "piles_with_more_insecure_picks": more,
        "piles_with_fewer_insecure_picks": fewer,
        "insecure_sign_test_p": sign_test_p(more, fewer),
        "cleared_only_by_tree": only_tree,
        "cleared_only_by_baseline": only_base,
        "cleared_sign_test_p": sign_test_p(only_tree, only_base),
        "environment_differences": environment_differences([baseline[s] for s in seeds], [tree[s] for s in seeds]),
    }


def _versions(records: list[dict]) -> dict[str, str]:
    """Each "python", "cpu" and "package.NAME" the records name, with their distinct values joined by " / "."""
    envs = [r.get("environment", {}) for r in records]
    keys = {k for env in envs for k in env if k in ("python", "cpu") or k.startswith("package.")}
    return {k: " / ".join(sorted({str(env.get(k, UNRECORDED)) for env in envs})) for k in keys}


def environment_differences(baseline: list[dict], tree: list[dict]) -> dict[str, list[str]]:
    """{"python", "cpu" or "package.NAME": [baseline's, tree's]} where the two sets of records ran under different
    ones; records from before the thirty-fifth session name none (UNRECORDED). The git revision is left out: a new
    tree or commit is what a comparison is for."""
    a, b = _versions(baseline), _versions(tree)
    pairs = {k: [a.get(k, UNRECORDED), b.get(k, UNRECORDED)] for k in sorted(set(a) | set(b))}
    return {k: v for k, v in pairs.items() if v[0] != v[1]}


def compare(paths: list[str], seed: int = 0, baseline: str = "") -> dict:
    return compare_series(load_series(paths), seed, baseline)


def compare_series(series: dict[str, dict[int, dict]], seed: int = 0, baseline: str = "") -> dict:
    """`compare` on series already loaded (load_series)."""
    labels = list(series)
    if baseline:
        if baseline not in series:
            raise UsageError(f"--baseline: no tree {baseline!r} in these runs (they hold {', '.join(labels)})")
        labels = [baseline] + [label for label in labels if label != baseline]
    return {
        "trees": {label: summarize(list(series[label].values()), seed) for label in labels},
        "pairs": [paired(series[labels[0]], series[b], (labels[0], b), seed) for b in labels[1:]],
        "bootstrap_seed": seed,
    }


def _environment_note(pair: dict) -> str:
    """What the pair's records say about the packages and processor they ran under, when they differ."""
    differences = pair["environment_differences"]
    for side, name in ((0, pair["baseline"]), (1, pair["tree"])):
        if differences and all(values[side] == UNRECORDED for values in differences.values()):
            return f"{name}'s records name no packages or processor (recorded since the thirty-fifth session)"
    changed = "; ".join(f"{k.removeprefix('package.')} {a} → {b}" for k, (a, b) in differences.items())
    return f"the two ran under other versions ({changed})" if changed else ""


def _interval(ci: tuple[float, float], percent: bool = True) -> str:
    return f"{ci[0]:.1%} – {ci[1]:.1%}" if percent else f"{ci[0]:+.0f} … {ci[1]:+.0f}"


def run(args) -> int:
    if args.plot and not args.plot.endswith(".png"):
        raise UsageError(f"--plot {args.plot}: expected a .png file name")
    series = load_series(args.runs)
    result = compare_series(series, args.seed, args.baseline)
    if args.plot:
        from executive.bench.unstack_report import plot_by_pile_size

        plot_by_pile_size({label: list(series[label].values()) for label in result["trees"]}, Path(args.plot))
    if args.json:
        print(json.dumps(result))
        return 0
    for label, a in result["trees"].items():
        print(
            f"{label}: {a['piles']} piles, cleared {a['cleared_rate']:.0%} ({_interval(a['cleared_rate_ci95'])}), "
            f"insecure picks {a['insecure_picks']}/{a['picks']} = {a['insecure_pick_rate']:.1%} "
            f"({_interval(a['insecure_pick_rate_ci95'])})"
        )
    for p in result["pairs"]:
        print(
            f"{p['tree']} against {p['baseline']} on {p['piles']} common piles: insecure picks "
            f"{p['insecure_picks_difference']:+d} ({_interval(p['insecure_picks_difference_ci95'], percent=False)}), "
            f"more on {p['piles_with_more_insecure_picks']} piles, fewer on {p['piles_with_fewer_insecure_picks']} "
            f"(sign test p = {p['insecure_sign_test_p']:.2f}); cleared by it only {p['cleared_only_by_tree']}, "
            f"by the baseline only {p['cleared_only_by_baseline']} (p = {p['cleared_sign_test_p']:.2f})"
        )
        if note := _environment_note(p):
            print(f"  note: {note}: piles can differ for that alone")
    print("(95 % intervals with whole piles resampled; the differences are tree minus baseline)")
    return 0
