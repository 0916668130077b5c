#!/usr/bin/env python3
"""Plots one pelt-bench time-against-error CSV (samples/bench/tradeoff.h) as a PNG.

    plot_tradeoffs.py CSV PNG [--title T] [--x-label X] [--y-label Y]

The CSV's columns are series,label,<time>,<error>,default,pareto[,extra...]. Time goes on x (log scale),
error on y (log scale when the positive errors span more than one decade, else linear). Each series gets
one marker and a line through its points in file order; the Pareto front (the pareto column) is a step
line through the front points; default points are circled and labelled "default". Errors of exactly
zero cannot sit on a log axis: they are drawn at a floor a decade below the smallest positive error,
with their own marker and a legend entry giving the floor. The x and y labels default to the CSV's 3rd
and 4th column names. Needs matplotlib (Debian: python3-matplotlib; scripts/install-deps.sh). The PNG is
written to a temporary beside PNG and renamed, so a failure leaves no partial file.
"""

import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")  # headless: no display needed
import matplotlib.pyplot as plt  # noqa: E402


def fail(message):
    print(f"plot_tradeoffs: {message}", file=sys.stderr)
    sys.exit(1)


def read_points(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        fail(f"cannot read '{path}': {e.strerror}")
    if not rows:
        fail(f"'{path}' is empty")
    header = rows[0]
    expected = ["series", "label", None, None, "default", "pareto"]
    if len(header) < 6 or any(e is not None and h != e for h, e in zip(header, expected)):
        fail(f"'{path}': header must start series,label,<time>,<error>,default,pareto, got {','.join(header)}")
    points = []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) < 6:
            fail(f"'{path}' line {line}: {len(row)} fields, need at least 6")
        try:
            time, error = float(row[2]), float(row[3])
        except ValueError:
            fail(f"'{path}' line {line}: time '{row[2]}' or error '{row[3]}' is not a number")
        if row[4] not in ("0", "1") or row[5] not in ("0", "1"):
            fail(f"'{path}' line {line}: default and pareto must be 0 or 1")
        points.append({"series": row[0], "label": row[1], "time": time, "error": error,
                       "default": row[4] == "1", "pareto": row[5] == "1"})
    return header, points


def main():
    parser = argparse.ArgumentParser(description="Plot a pelt-bench time-against-error CSV as a PNG.")
    parser.add_argument("csv", help="CSV written by pelt-bench --csv-dir")
    parser.add_argument("png", help="PNG to write")
    parser.add_argument("--title", default="")
    parser.add_argument("--x-label", help="default: the CSV's 3rd column name")
    parser.add_argument("--y-label", help="default: the CSV's 4th column name")
    args = parser.parse_args()

    header, points = read_points(args.csv)
    skipped = [p for p in points if not (math.isfinite(p["time"]) and math.isfinite(p["error"]))]
    for p in skipped:
        print(f"plot_tradeoffs: {p['series']} {p['label']}: time or error not finite, not plotted",
              file=sys.stderr)
    points = [p for p in points if p not in skipped]
    if not points:
        fail(f"'{args.csv}' has no point with a finite time and error")
    if any(p["time"] <= 0 for p in points):
        fail("every time must be > 0 for the log x axis")
    if any(p["error"] < 0 for p in points):
        fail("errors must be >= 0")

    positive = [p["error"] for p in points if p["error"] > 0]
    log_y = bool(positive) and max(positive) / min(positive) > 10.0
    # Zero errors on a log axis: drawn at an explicit floor, marked as such in the legend.
    floor = min(positive) / 10.0 if log_y else 0.0
    has_zero = any(p["error"] == 0 for p in points)

    def y_of(p):
        return p["error"] if p["error"] > 0 or not log_y else floor

    fig, ax = plt.subplots(figsize=(8, 5), dpi=100)
    markers = ["o", "s", "^", "D", "v", "P", "X", "*"]
    series = list(dict.fromkeys(p["series"] for p in points))
    for i, name in enumerate(series):
        members = [p for p in points if p["series"] == name]
        ax.plot([p["time"] for p in members], [y_of(p) for p in members], marker=markers[i % len(markers)],
                markersize=5, linewidth=1, label=name)
        # Labels alternate above and below the line, so neighbours with nearly equal values stay legible.
        for j, p in enumerate(members):
            ax.annotate(p["label"], (p["time"], y_of(p)), textcoords="offset points",
                        xytext=(4, 4) if j % 2 == 0 else (4, -11), fontsize=7, color="0.3")
    if has_zero and log_y:
        zeros = [p for p in points if p["error"] == 0]
        ax.plot([p["time"] for p in zeros], [floor] * len(zeros), linestyle="none", marker="x", color="black",
                markersize=8, label=f"error = 0, drawn at {floor:.1e}")

    front = sorted((p for p in points if p["pareto"]), key=lambda p: (p["time"], y_of(p)))
    if front:
        # The staircase bounding the dominated region: right from each front point, then down to the next.
        ax.step([p["time"] for p in front], [y_of(p) for p in front], where="post", color="black",
                linestyle="--", linewidth=1.2, label="Pareto front", zorder=1)

    defaults = [p for p in points if p["default"]]
    for n, p in enumerate(defaults):
        ax.plot(p["time"], y_of(p), linestyle="none", marker="o", markersize=14, markerfacecolor="none",
                markeredgecolor="red", markeredgewidth=1.5, label="default" if n == 0 else None)
        ax.annotate("default", (p["time"], y_of(p)), textcoords="offset points", xytext=(-16, 10),
                    fontsize=8, color="red")

    ax.set_xscale("log")
    if log_y:
        ax.set_yscale("log")
    ax.set_xlabel(args.x_label or header[2])
    ax.set_ylabel(args.y_label or header[3])
    if args.title:
        ax.set_title(args.title)
    ax.grid(True, which="major", linewidth=0.5, alpha=0.5)
    ax.legend(fontsize=8)
    fig.tight_layout()

    directory = os.path.dirname(os.path.abspath(args.png))
    temporary = os.path.join(directory, f".{os.path.basename(args.png)}.tmp{os.getpid()}")
    try:
        fig.savefig(temporary, format="png", dpi=100)
        os.replace(temporary, args.png)
    except OSError as e:
        if os.path.exists(temporary):
            os.remove(temporary)
        fail(f"cannot write '{args.png}': {e.strerror}")
    print(f"plot_tradeoffs: wrote {args.png}")


if __name__ == "__main__":
    main()
