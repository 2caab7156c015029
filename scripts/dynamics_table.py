#!/usr/bin/env python3
"""Takes apart the dynamics FID from the dynamics.csv that `stylemotion eval --dynamics-table`
writes (docs/evaluation.md): per repeat, the FID of the floor, the network's output and the
post-processed clips against the test windows; the same with a group of contents swapped, row
for row, for the matched floor's windows of the same labels; within that group alone; and by
feature kind (speed, acceleration, jerk).

    python3 scripts/dynamics_table.py EVAL_DIR/dynamics.csv [--group raise-up-both-hands,...]

Needs numpy. The FID is the protocol's; a column that does not vary over the test windows adds
nothing to it and is dropped.
"""

import argparse
import csv

import numpy as np


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    meta = np.array([r[:4] for r in body])
    values = np.array([[float(v) for v in r[4:]] for r in body])
    columns = header[4:]
    varying = values[meta[:, 0] == "test"].std(0) > 0
    return meta, values[:, varying], [c for c, v in zip(columns, varying) if v]


def gaussian(x):
    return x.mean(0), np.cov(x, rowvar=False)


def sqrt_psd(a):
    w, v = np.linalg.eigh((a + a.T) / 2)
    return (v * np.sqrt(np.clip(w, 0, None))) @ v.T


def fid(a, b):
    (m1, s1), (m2, s2) = a, b
    r = sqrt_psd(s2)
    return float(((m1 - m2) ** 2).sum() + np.trace(s1) + np.trace(s2) - 2 * np.trace(sqrt_psd(r @ s1 @ r)))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("table")
    p.add_argument("--group", help="contents (comma-separated) to swap for the floor's windows together")
    args = p.parse_args()
    meta, x, columns = load(args.table)
    sets, repeats, contents = meta[:, 0], meta[:, 1].astype(int), meta[:, 2]
    test = sets == "test"
    reference = gaussian(x[test])
    n_repeats = repeats[sets == "floor"].max() + 1
    group = args.group.split(",") if args.group else []

    def block(name, r):
        return x[(sets == name) & (repeats == r)], contents[(sets == name) & (repeats == r)]

    def show(label, values):
        print(f"{label:<50} " + " ".join(f"{v:7.3f}" for v in values) + f"   mean {np.mean(values):.3f}")

    print(f"{len(x[test])} test windows, {n_repeats} repeats, {len(columns)} varying features")
    for name in ["floor", "generated", "post-processed"]:
        show(f"{name}", [fid(gaussian(block(name, r)[0]), reference) for r in range(n_repeats)])
    if group:
        for name in ["generated", "post-processed"]:
            swapped = []
            for r in range(n_repeats):
                rows, labels = block(name, r)
                rows, floor = rows.copy(), block("floor", r)[0]
                chosen = np.isin(labels, group)
                rows[chosen] = floor[chosen]
                swapped.append(fid(gaussian(rows), reference))
            show(f"{name}, the group as the floor's windows", swapped)
        inside = gaussian(x[test & np.isin(contents, group)])
        for name in ["floor", "generated", "post-processed"]:
            values = []
            for r in range(n_repeats):
                rows, labels = block(name, r)
                values.append(fid(gaussian(rows[np.isin(labels, group)]), inside))
            show(f"{name}, within the group", values)
    for kind in ["speed", "acceleration", "jerk"]:
        k = [i for i, c in enumerate(columns) if c.endswith("_" + kind)]
        ref = gaussian(x[test][:, k])
        for name in ["floor", "post-processed"]:
            show(f"{name}, {kind} features only", [fid(gaussian(block(name, r)[0][:, k]), ref) for r in range(n_repeats)])


if __name__ == "__main__":
    main()
