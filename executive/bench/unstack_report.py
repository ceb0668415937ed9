"""What `executive bench unstack --out DIR` writes: per-episode records, a markdown table, plots."""

from __future__ import annotations

import json
from pathlib import Path

# how a pick's grasp was made (bench.unstack.grasp_kind)
GRASP_KINDS = ("leaning", "shifted", "turned", "widened", "shallow", "as_detected")
TARGET_KINDS = ("covered", "free")  # whether something rested on the picked object (bench.unstack.insecure_by_target)


def piles_without(n: int) -> str:
    """'1 pile has none' / '3 piles have none': how many piles admit no secure order."""
    return f"{n} pile has none" if n == 1 else f"{n} piles have none"


def markdown_table(result: dict) -> str:
    rows = [
        "| tree | episodes | cleared | objects removed | insecure picks | of them on piles with a secure order "
        "| failed grasps | retries | ticks | sim s / object | wall s / object |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for tree, a in result["trees"].items():
        rows.append(
            f"| `{Path(tree).name}` | {a['episodes']} | {a['cleared_rate']:.0%} | {a['removed']}/{a['objects']} | "
            f"{a['insecure_picks']}/{a['picks']} ({a['insecure_pick_rate']:.1%}{_ci95(a)}) | "
            f"{a['insecure_picks_on_piles_with_secure_order']} ({piles_without(a['piles_without_secure_order'])}) | "
            f"{a['failed_grasps']}/{a['picks']} ({a['failed_grasp_rate']:.1%}) | {a['retries']} | {a['ticks']} | "
            f"{(a['sim_s_per_object'] or 0):.1f} | {(a['wall_s_per_object'] or 0):.1f} |"
        )
    rows += _split_table(
        result,
        "insecure_by_grasp",
        GRASP_KINDS,
        "Insecure picks by the kind of grasp (leaning: the hand came down the normal of a leaning surface; shifted: "
        "the centre moved along the pads to fit; turned: the closing axis turned from the rectangle's to fit; widened: "
        "the rectangle opened wider to fit; shallow: the target rests on something, so the pads closed high; as "
        "detected: none of these):",
    )
    rows += _split_table(
        result,
        "failed_by_grasp",
        GRASP_KINDS,
        "Failed grasps (VerifyHeld found the hand empty after the lift) / picks it checked, by the kind of grasp:",
    )
    rows += _split_table(
        result,
        "insecure_by_target",
        TARGET_KINDS,
        "Insecure picks by what the fingers picked (ground truth when the pick began; covered: something "
        "rested on it, a perception or choice mistake; free: nothing did, so what moved was pushed, dragged or "
        "lost its support):",
    )
    rows += _left_table(result)
    rows += _set_back_table(result)
    rows += _phase_table(result)
    return "\n".join(rows) + "\n"


def _ci95(a: dict) -> str:
    """'; 95 % 1.6–4.3%' when the run recorded the interval (piles resampled), else nothing."""
    ci = a.get("insecure_pick_rate_ci95")
    return f"; 95 % {ci[0]:.1%}–{ci[1]:.1%}" if ci else ""


def _set_back_table(result: dict) -> list[str]:
    """The test lifts of the trees that make them (bench.unstack.set_back); nothing when no tree does."""
    trees = {t: a["set_back"] for t, a in result["trees"].items() if a.get("set_back", {}).get("tested")}
    if not trees:
        return []
    rows = [
        "",
        "Test lifts (the hand lifted the gripped object 12 mm and looked; set back: something rose with it, so it "
        "was put back down; covered: of those, ground truth had something resting on it; insecure: a set-back "
        "pick that still disturbed a neighbour):",
        "",
        "| tree | tested | set back | covered | insecure |",
        "|---|---|---|---|---|",
    ]
    for tree, c in trees.items():
        rows.append(f"| `{Path(tree).name}` | {c['tested']} | {c['set_back']} | {c['covered']} | {c['insecure']} |")
    return rows


def _phase_table(result: dict) -> list[str]:
    """Each tree's insecure picks by the step of the pick during which a neighbour first went past the rule
    (bench.unstack.insecure_by_phase), the phases most frequent over all trees first; nothing for results
    recorded before the phase was kept."""
    by_tree = {t: a.get("insecure_by_phase") or {} for t, a in result["trees"].items()}
    totals: dict[str, int] = {}
    for counts in by_tree.values():
        for phase, n in counts.items():
            totals[phase] = totals.get(phase, 0) + n
    if not totals:
        return []
    phases = sorted(totals, key=lambda p: (-totals[p], p))
    rows = [
        "",
        "Insecure picks by the step of the pick during which a neighbour first went past the rule (the tree's "
        "running leaf at that tick):",
        "",
        "| tree | " + " | ".join(phases) + " |",
        "|---" * (len(phases) + 1) + "|",
    ]
    for tree, counts in by_tree.items():
        rows.append(f"| `{Path(tree).name}` | " + " | ".join(str(counts.get(p, 0)) for p in phases) + " |")
    return rows


def _left_table(result: dict) -> list[str]:
    """Where each tree's objects not in the tray ended (places in twin.episode.LEFT_PLACES order), and the
    piles it called done that were not cleared; nothing for results recorded before this was kept."""
    places = next((list(a["objects_left"]) for a in result["trees"].values() if a.get("objects_left")), [])
    if not places:
        return []
    rows = [
        "",
        "Where the objects not in the tray ended (hand: hanging on the open hand; table: dropped on the way or "
        "knocked out of the pile area; done, not cleared: piles the tree ended with SUCCESS, the pile area empty):",
        "",
        "| tree | " + " | ".join(places) + " | done, not cleared |",
        "|---" * (len(places) + 2) + "|",
    ]
    for tree, a in result["trees"].items():
        left = a.get("objects_left", {})
        counts = " | ".join(str(left.get(k, 0)) for k in places)
        rows.append(f"| `{Path(tree).name}` | {counts} | {a.get('piles_done_not_cleared', 0)} |")
    return rows


def _split_table(result: dict, key: str, kinds: tuple[str, ...], intro: str) -> list[str]:
    """The lines of a table of counts / picks per tree (insecure or failed), one column per kind in
    result[tree][key]."""
    rows = ["", intro, "", "| tree | " + " | ".join(k.replace("_", " ") for k in kinds) + " |"]
    rows.append("|---" * (len(kinds) + 1) + "|")
    for tree, a in result["trees"].items():
        counts = a.get(key, {})
        rows.append(f"| `{Path(tree).name}` | " + " | ".join(_ratio(*counts.get(k, (0, 0))) for k in kinds) + " |")
    return rows


def _ratio(insecure: int, picks: int) -> str:
    return f"{insecure}/{picks} ({insecure / picks:.1%})" if picks else "0/0"


def write_report(out: Path, records: list[dict], result: dict) -> None:
    with open(out / "episodes.jsonl", "w") as f:
        for r in records:
            f.write(json.dumps(r) + "\n")
    (out / "results.json").write_text(json.dumps(result, indent=1))
    (out / "results.md").write_text(markdown_table(result))
    trees = sorted({r["tree"] for r in records})
    plot_by_pile_size({Path(t).name: [r for r in records if r["tree"] == t] for t in trees}, out / "unstack.png")


def plot_by_pile_size(series: dict[str, list[dict]], path: Path) -> None:
    """Cleared rate and insecure picks per pick against the objects in the pile, one line per label's episode
    records, as a PNG at path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for label, mine in series.items():
        counts = sorted({r["objects"] for r in mine})
        cleared = [
            sum(r["cleared"] for r in mine if r["objects"] == n) / sum(r["objects"] == n for r in mine) for n in counts
        ]
        insecure = [
            sum(r["insecure_picks"] for r in mine if r["objects"] == n)
            / max(1, sum(r["picks"] for r in mine if r["objects"] == n))
            for n in counts
        ]
        axes[0].plot(counts, cleared, marker="o", label=label)
        axes[1].plot(counts, insecure, marker="o", label=label)
    axes[0].set(xlabel="objects in the pile", ylabel="piles cleared", ylim=(-0.05, 1.05), title="Cleared rate")
    axes[1].set(xlabel="objects in the pile", ylabel="insecure picks / picks", title="Insecure picks")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
