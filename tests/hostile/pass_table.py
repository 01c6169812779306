"""The table of the hostile pass: run the suite (``--runxfail``: the marks of items other helpers
own are ignored, so each case shows what the product does today) and count cases and passes per
category.

    PYTHONPATH=. python tests/hostile/pass_table.py [-m "not slow"] [other pytest options]

Prints a Markdown table (category, cases, passed, failed) and the failing cases. A kill test
counts each kill point as a case (``record_property("kill_points", n)``).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: Test function name prefix -> category (first match wins).
CATEGORIES = [
    ("test_a_huge_number_on_the_command_line", "command-line numbers"),
    ("test_a_huge_number_anywhere", "TOML: huge or tiny numbers at every number"),
    ("test_integers_too_long", "TOML: huge or tiny numbers at every number"),
    ("test_numbers_at_the_magnitude", "TOML: huge or tiny numbers at every number"),
    ("test_trajectory_magnitudes", "TOML: huge or tiny numbers at every number"),
    ("test_integer_fields", "TOML: huge or tiny numbers at every number"),
    ("test_deep_nesting", "TOML: nesting"),
    ("test_a_deep_table", "TOML: nesting"),
    ("test_nesting_up_to", "TOML: nesting"),
    ("test_moderate_nesting", "TOML: nesting"),
    ("test_tables_given_as_dicts", "TOML: nesting"),
    ("test_a_huge_file", "TOML: file size, encoding, kind of file"),
    ("test_odd_", "TOML: file size, encoding, kind of file"),
    ("test_crlf", "TOML: file size, encoding, kind of file"),
    ("test_the_bundled_scenario", "TOML: file size, encoding, kind of file"),
    ("test_output_into", "standard streams: full disk, closed pipe, ASCII terminal"),
    ("test_a_reader", "standard streams: full disk, closed pipe, ASCII terminal"),
    ("test_a_closed_stdout", "standard streams: full disk, closed pipe, ASCII terminal"),
    ("test_an_ascii", "standard streams: full disk, closed pipe, ASCII terminal"),
    ("test_one_line", "messages: control characters in keys, values, names"),
    ("test_input_error", "messages: control characters in keys, values, names"),
    ("test_limit_error", "messages: control characters in keys, values, names"),
    ("test_hostile_characters", "messages: control characters in keys, values, names"),
    ("test_control_characters", "messages: control characters in keys, values, names"),
    ("test_warnings_about", "messages: control characters in keys, values, names"),
    ("test_bad_output_path", "output folders: symlinks, files, permissions"),
    ("test_unwritable", "output folders: symlinks, files, permissions"),
    ("test_current_folder", "output folders: symlinks, files, permissions"),
    ("test_mount_point", "output folders: symlinks, files, permissions"),
    ("test_good_output", "output folders: symlinks, files, permissions"),
    ("test_report_folder_holding", "report/sweep folder holding something else"),
    ("test_sweep_out", "report/sweep folder holding something else"),
    ("test_a_kill_before", "kills before each file-system operation (kill points)"),
    ("test_kills_during", "kills before each file-system operation (kill points)"),
    ("test_the_next_run", "leftovers of killed runs, fallback without exchange"),
    ("test_a_previous_report_set_aside", "leftovers of killed runs, fallback without exchange"),
    ("test_fallback", "leftovers of killed runs, fallback without exchange"),
    ("test_the_exchange", "leftovers of killed runs, fallback without exchange"),
    ("test_a_signal_at_each_stage", "signals at each stage of a real run; races"),
    ("test_two_reports", "signals at each stage of a real run; races"),
    ("test_concurrent", "signals at each stage of a real run; races"),
    ("test_an_unknown_element", "URDF intake (owner: arms)"),
    ("test_a_long_chain", "URDF intake (owner: arms)"),
    ("test_a_short_chain", "URDF intake (owner: arms)"),
    ("test_a_disconnected", "URDF intake (owner: arms)"),
    ("test_bounds_", "bounds: methods, large arms, non-finite (owner: bounds)"),
    ("test_nothing_non_finite", "bounds: methods, large arms, non-finite (owner: bounds)"),
    ("test_simulate_in_a_read_only", "JIT and pre-training (owner: studies)"),
    ("test_a_signal_during_the_jit", "JIT and pre-training (owner: studies)"),
    ("test_pretraining", "JIT and pre-training (owner: studies)"),
    ("test_", "atomic replacement: failures, interrupts, single files"),
]


def category(name: str) -> str:
    return next(cat for prefix, cat in CATEGORIES if name.startswith(prefix))


def main(argv: list[str]) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        xml = Path(tmp) / "hostile.xml"
        cmd = [sys.executable, "-m", "pytest", str(HERE), "-q", "--runxfail", f"--junitxml={xml}"]
        subprocess.run([*cmd, *argv], check=False)
        root = ET.parse(xml).getroot()
    counts: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    failing = []
    for case in root.iter("testcase"):
        if case.find("skipped") is not None:
            continue
        name = case.get("name", "")
        props = {p.get("name"): p.get("value") for p in case.iter("property")}
        weight = int(props.get("kill_points", 1))
        ok = case.find("failure") is None and case.find("error") is None
        c = counts[category(name)]
        c[0] += weight
        c[1] += weight if ok else 0
        if not ok:
            failing.append(name)
    print("\n| category | cases | passed | failed |\n|---|---|---|---|")
    order = list(dict.fromkeys(cat for _, cat in CATEGORIES))
    for cat in sorted(counts, key=order.index):
        n, p = counts[cat]
        print(f"| {cat} | {n} | {p} | {n - p} |")
    total, passed = (sum(v[i] for v in counts.values()) for i in (0, 1))
    print(f"| **total** | **{total}** | **{passed}** | **{total - passed}** |")
    if failing:
        print("\nfailing: " + ", ".join(failing))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
