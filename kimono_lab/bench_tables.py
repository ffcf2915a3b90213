"""The benchmark's tables in docs/benchmark.md, written from bench/results.json, so that the
manual shows what the last ``make bench`` measured and nothing typed by hand.

    python scripts/bench.py --tables        # rewrite the tables from the existing results

Each table sits between ``<!-- bench:NAME -->`` and ``<!-- /bench:NAME -->`` in the page.
"""
import re

KIMONO_ROWS = (
    # (label, key of the ratio, key of the milliseconds, ratio against)
    ("handler backend (default)", "full_frame_ratio_vs_baked", "handler_ms_median", "handler_ratio_spread"),
    ("drivers backend", "drivers_ratio_vs_baked", "drivers_ms_median", "drivers_ratio_spread"),
    ("baked F-curves, no add-on code", None, "baked_ms_median", None),
    ("skinning only (no shape keys)", "skinning_ratio_vs_baked", "skinning_ms_median", "skinning_ratio_spread"),
    ("Blender cloth simulation of the garment (default settings, {cloth_frames} frames)", "cloth_ratio_vs_baked",
     "cloth_ms_median", None),
    ("the handler's values written into the key values from Python, nothing computed", "write_tagged_ratio_vs_baked",
     "write_tagged_ms_median", "write_tagged_ratio_spread"),
    ("the same values written into the evaluated Key only", "write_evaluated_ratio_vs_baked",
     "write_evaluated_ms_median", "write_evaluated_ratio_spread"),
    ("handler backend with the body guard as by default in the viewport (the fast guard: the body searched part by "
     "part, the whole garment), body shown (vs baked with the body shown, {baked_body_ms_median:.1f} ms)",
     "guard_all_ratio_vs_baked_body", "guard_all_ms_median", "guard_all_ratio_spread"),
    ("the same with the exact guard (as by default in renders: a Shrinkwrap against the body's exposed skin, then "
     "the ray test, the whole garment)", "guard_exact_all_ratio_vs_baked_body", "guard_exact_all_ms_median",
     "guard_exact_all_ratio_spread"),
    ("the same, the exact guard on the joints' regions only", "guard_ratio_vs_baked_body", "guard_ms_median",
     "guard_ratio_spread"),
    ("the same, the Shrinkwrap alone (*Ray Test* off)", "guard_no_rays_ratio_vs_baked_body", "guard_no_rays_ms_median",
     "guard_no_rays_ratio_spread"),
    ("the same, a Shrinkwrap alone against the whole body surface (*Exposed Skin Only* and *Ray Test* off)",
     "guard_body_ratio_vs_baked_body", "guard_body_ms_median", "guard_body_ratio_spread"),
)


def kimono_table(results):
    kimono = results["kimono"]
    lines = ["| way | vs baked (repeats) | ms/frame |", "| --- | ---: | ---: |"]
    for label, ratio, ms, spread in KIMONO_ROWS:
        if ms not in kimono:
            continue
        value = "1.00" if ratio is None else f"{kimono[ratio]:.2f}"
        if spread and spread in kimono:
            low, high = kimono[spread]
            value += f" ({low:.2f}–{high:.2f})"
        lines.append(f"| {label.format(**kimono)} | {value} | {kimono[ms]:.1f} |")
    return "\n".join(lines)


def scaling_table(results):
    lines = ["| vertices | targets | joints | handler µs (median / p95) | handler | drivers (count) | skinning only "
             "| written from Python | baked ms | peak memory |",
             "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    seen = set()
    for series in results.get("scaling", {}).values():
        for row in series:
            size = (row["vertices"], row["targets"], row["joints"])
            if size in seen:
                continue
            seen.add(size)
            lines.append(f"| {row['vertices']:,} | {row['targets']} | {row['joints']} "
                         f"| {row['handler_us_median']:.0f} / {row['handler_us_p95']:.0f} "
                         f"| {row['full_frame_ratio_vs_baked']:.2f} | {row['drivers_ratio_vs_baked']:.2f} ({row['drivers']}) "
                         f"| {row['skinning_ratio_vs_baked']:.2f} | {row['write_tagged_ratio_vs_baked']:.2f} "
                         f"| {row['baked_ms_median']:.1f} | {row['peak_rss_mb']:.0f} MB |")
    return "\n".join(lines)


def machine_line(results):
    machine = results["machine"]
    return (f"Measured by `{results['command'].strip()}` in {results['seconds']:.0f} s on {machine['cpus']} CPU cores "
            f"({machine['processor']}, Linux), Blender {machine['blender']}, Python {machine['python']}.")


def kimono_handler_line(results):
    kimono = results["kimono"]
    return (f"The handler's own Python time per frame (its `frame_change_pre` plus `frame_change_post`, measured "
            f"inside the frames above): **{kimono['handler_us_median']:.0f} µs median, "
            f"{kimono['handler_us_p95']:.0f} µs p95**; it wrote key values {kimono['handler_writes']} times.")


TABLES = {"machine": machine_line, "kimono": kimono_table, "kimono-handler": kimono_handler_line,
          "scaling": scaling_table}


def rewrite(page, results):
    """``page``'s text with every marked table replaced by the one ``results`` gives."""
    for name, make in TABLES.items():
        pattern = re.compile(rf"(<!-- bench:{name} -->\n).*?(<!-- /bench:{name} -->)", re.S)
        if not pattern.search(page):
            raise ValueError(f"the page has no <!-- bench:{name} --> block")
        page = pattern.sub(lambda m: m.group(1) + make(results) + "\n" + m.group(2), page)
    return page
