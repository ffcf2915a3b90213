"""Contact sheets and ratio plots for the demo, drawn with matplotlib."""
import json
import os

import matplotlib

matplotlib.use("Agg")  # headless: no display on render machines
import matplotlib.pyplot as plt  # noqa: E402


def contact_sheet(rows, out_path, columns=8, title=""):
    """``rows``: list of (label, [png paths]); picks ``columns`` evenly spaced frames per row."""
    picked = []
    for label, paths in rows:
        if len(paths) > columns:
            step = (len(paths) - 1) / (columns - 1)
            paths = [paths[round(i * step)] for i in range(columns)]
        picked.append((label, paths))
    width = max(len(paths) for _, paths in picked)
    figure, axes = plt.subplots(len(picked), width, figsize=(2.0 * width, 2.0 * len(picked) + 0.4), squeeze=False)
    for r, (label, paths) in enumerate(picked):
        for c in range(width):
            ax = axes[r][c]
            ax.axis("off")
            if c < len(paths):
                ax.imshow(plt.imread(paths[c]))
                ax.set_title(os.path.splitext(os.path.basename(paths[c]))[0].split("_")[-1], fontsize=7)
        axes[r][0].text(-0.05, 0.5, label, transform=axes[r][0].transAxes, rotation=90, ha="right", va="center", fontsize=9)
    if title:
        figure.suptitle(title, fontsize=11)
    figure.tight_layout()
    figure.savefig(out_path, dpi=110)
    plt.close(figure)
    return out_path


def ratio_plot(evaluate_jsonl, out_path, fps=24, title="Blend ratio of every target"):
    """One panel per joint: each of its targets' key value over time, from ``kimono_cli.py evaluate``."""
    with open(evaluate_jsonl) as handle:
        lines = [json.loads(line) for line in handle]
    header, frames = lines[0], lines[1:]
    joints = list(header["database"]["joints"])
    figure, axes = plt.subplots(len(joints), 1, figsize=(8, 1.9 * len(joints)), sharex=True, squeeze=False)
    seconds = [f["frame"] / fps for f in frames]
    for ax, joint in zip(axes[:, 0], joints):
        for target in header["database"]["targets"]:
            if target["joint"] == joint:
                ax.plot(seconds, [f["keys"][target["name"]] for f in frames], label=target["name"])
        ax.set_ylabel(joint, fontsize=8)
        ax.set_ylim(-0.05, 1.05)
        ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.0, 0.5))
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    figure.suptitle(f"{title} ({header['database']['mode']} mode)", fontsize=11)
    figure.tight_layout()
    figure.savefig(out_path, dpi=110)
    plt.close(figure)
    return out_path
