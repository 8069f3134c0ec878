"""Print the A/B table of ``bench_thesis_ab.py`` runs: ``compare_thesis_ab.py A1.json B1.json [A2.json B2.json ...]``
(A = previous commit, B = this one; per case the median over all A runs and all B runs)."""
import json
import statistics
import sys


def main(paths):
    runs = [json.load(open(p)) for p in paths]
    A, B = runs[0::2], runs[1::2]
    for solver in A[0]:
        print(f"\n{solver}: per case median solve time [ms] (A = previous commit, B = this one), B/A, "
              f"J/J_hover difference (relative)")
        ratios, worst = [], 0.0
        for i, row in enumerate(A[0][solver]["rows"]):
            ta = statistics.median(r[solver]["rows"][i]["median_s"] for r in A)
            tb = statistics.median(r[solver]["rows"][i]["median_s"] for r in B)
            ja, jb = row["objective_over_hover"], B[0][solver]["rows"][i]["objective_over_hover"]
            d = abs(jb - ja) / abs(ja)
            worst = max(worst, d)
            ratios.append(tb / ta)
            print(f"  {row['case']:34s} A {1e3 * ta:7.1f}  B {1e3 * tb:7.1f}  B/A {tb / ta:5.2f}  "
                  f"iter {row['iterations']:3d}/{B[0][solver]['rows'][i]['iterations']:3d}  dJ {d:.1e}")
        ma = statistics.median(statistics.median(r[solver]["rows"][i]["median_s"] for r in A) for i in range(12))
        mb = statistics.median(statistics.median(r[solver]["rows"][i]["median_s"] for r in B) for i in range(12))
        print(f"  median over cases: A {1e3 * ma:.1f} ms, B {1e3 * mb:.1f} ms, ratio {mb / ma:.2f}; "
              f"per-case ratios median {statistics.median(ratios):.2f}; largest optimum difference {worst:.1e}")


if __name__ == "__main__":
    main(sys.argv[1:])
