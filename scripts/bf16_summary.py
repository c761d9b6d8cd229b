#!/usr/bin/env python3
"""summary.md of scripts/bf16-check.sh: the BF16 figures of one `ir2l bench --precision bf16
--paper-update --json` run beside FP32's, and the targets of the BF16 path that ran (kernels/README.md,
"BF16"). Usage: bf16_summary.py OUT TESTS_OK (OUT holds bench.json and cpu.txt; TESTS_OK 1 or 0)."""
import json
import sys

FIGURES = ("dense_512x512_tanh_samples_per_s", "inference_samples_per_s", "ppo_update_sample_epochs_per_s")


def targets(b):
    """(figure, measured text, target text, met) for the path that ran; none for the emulation."""
    ppo = b["ppo_update_sample_epochs_per_s"]["ratio_to_fp32"]
    if b["path"] == "avx512bf16":
        return [("PPO update, BF16 / FP32", f"{ppo:.2f}x", ">= 1.6x", ppo >= 1.6)]
    if b["path"] != "amx":
        return []
    inference = b["inference_samples_per_s"]["ratio_to_fp32"]
    dense = b["dense_512x512_tanh_samples_per_s"]["fraction_of_peak"]
    update = b["paper_update"]["bf16_wide_s"]
    return [
        ("PPO update, BF16 / FP32", f"{ppo:.2f}x", ">= 5x", ppo >= 5),
        ("inference (four towers), BF16 / FP32", f"{inference:.2f}x", ">= 4x", inference >= 4),
        ("dense 512x512 + Tanh, of the AMX peak", f"{dense:.0%}", ">= 50 %", dense >= 0.5),
        ("one paper-scale update (BF16, wide layout)", f"{update:.1f} s", "<= 6 s", update <= 6),
    ]


def main(out, tests_ok):
    with open(f"{out}/bench.json") as f:
        b = json.load(f)["bf16"]
    with open(f"{out}/cpu.txt") as f:
        cpu = f.read().strip().replace("\n", "  \n")
    p = b["paper_update"]
    lines = [
        f"# BF16 check: path `{b['path']}` (available: {', '.join(b['paths_available'])})",
        "",
        cpu,
        "",
        f"BF16 tests: {'passed' if tests_ok else 'FAILED'} (tests.log)",
        "",
        f"Measured peak of the BF16 unit: {b['peak_gflops']:.0f} GFLOP/s ({b['peak_source']})",
        "",
        "| figure | BF16 | FP32 | BF16 / FP32 | of peak |",
        "|---|---|---|---|---|",
    ]
    for key in FIGURES:
        f = b[key]
        lines.append(
            f"| {key} | {f['fast']:.4g} | {f['fp32']:.4g} | {f['ratio_to_fp32']:.2f}x | {f['fraction_of_peak']:.0%} |"
        )
    lines.append(
        f"| one paper-scale update, s (BF16 wide layout; FP32 paper layout) | {p['bf16_wide_s']:.1f} | "
        f"{p['fp32_paper_s']:.1f} | {p['ratio']:.2f}x | |"
    )
    rows = targets(b)
    if rows:
        lines += ["", "| figure | measured | target | met |", "|---|---|---|---|"]
        lines += [f"| {name} | {value} | {target} | {'yes' if met else 'no'} |" for name, value, target, met in rows]
    else:
        lines += ["", "No BF16 unit: the emulation ran; its speed is not a target."]
    with open(f"{out}/summary.md", "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2] == "1")
