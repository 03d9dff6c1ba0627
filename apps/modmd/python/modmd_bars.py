"""Bar chart of a `modmd compare neighbours` table: step time and candidates per particle.

    modmd_bars.py TABLE.csv -o chart.png"""
import argparse
import csv
import sys


def main(argv):
    ap = argparse.ArgumentParser(prog="modmd compare neighbours --plot")
    ap.add_argument("csv")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = list(csv.DictReader(open(a.csv)))
    labels = [f"{r['geometry']}\n{r['mode']}" if r["finder"] == "cell-list" else r["finder"] for r in rows]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.5), dpi=100)
    x = range(len(rows))
    a1.bar(x, [float(r["step_s"]) * 1e3 for r in rows], color="tab:blue")
    a1.set_ylabel("time per step [ms]")
    a2.bar(x, [float(r["candidates_per_particle"]) for r in rows], color="tab:orange", label="measured")
    a2.plot(x, [float(r["expected_candidates_per_particle"]) for r in rows], "k_", ms=20, label="expected")
    a2.set_ylabel("candidate pairs per particle")
    a2.legend()
    for ax in (a1, a2):
        ax.set_xticks(list(x))
        ax.set_xticklabels(labels, fontsize=7)
    fig.tight_layout()
    fig.savefig(a.output)
    print(a.output)


if __name__ == "__main__":
    main(sys.argv[1:])
