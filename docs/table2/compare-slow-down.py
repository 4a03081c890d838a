#!/usr/bin/env python3
"""What the stopped-fold slow-down does to Table 2: compares docs/table2/ (the default
tuning) with docs/table2/no-slow-down/ (`ameoba optimize --table --tuning
crawl_fraction=1 --out docs/table2/no-slow-down`). Prints the figures that README.md
quotes. Run from the repository root: python3 docs/table2/compare-slow-down.py"""
import csv
import statistics as st

def cells(path):
    return {(r["B_m"], r["alpha_rad"]): r for r in csv.DictReader(open(path))}

def best_stopped(path):
    best = {}
    for r in csv.DictReader(open(path)):
        if r["fold"] != "stopped" or r["safe"] != "true":
            continue
        k, e = (r["B_m"], r["alpha_rad"]), float(r["total_j"])
        if k not in best or e < best[k]["e"]:
            best[k] = {"e": e, "beta": float(r["beta_pi"]), "turn": float(r["turn_j"]), "transform": float(r["transform_j"])}
    return best

a, b = cells("docs/table2/table2.csv"), cells("docs/table2/no-slow-down/table2.csv")
both = [k for k in a if a[k]["beta_pi"] and b[k]["beta_pi"]]
moved = [k for k in both if a[k]["beta_pi"] != b[k]["beta_pi"] or a[k]["total_j"] != b[k]["total_j"]]
feasible = lambda t: sum(1 for k in t if t[k]["beta_pi"])
folds = sorted({a[k]["fold"] for k in both})
print(f"eq. 30 winners: {len(both)} cells feasible in both, {len(moved)} with another beta or energy; winners' folds: {', '.join(folds)}")
print(f"feasible cells: {feasible(a)} with the slow-down, {feasible(b)} without")
sa, sb = best_stopped("docs/table2/table2-candidates.csv"), best_stopped("docs/table2/no-slow-down/table2-candidates.csv")
common = [k for k in sa if k in sb]
rel = [sb[k]["e"] / sa[k]["e"] - 1 for k in common]
beta = [abs(sb[k]["beta"] - sa[k]["beta"]) for k in common]
print(f"best stopped-fold candidate: safe in {len(sa)} cells with the slow-down, {len(sb)} without, {len(common)} in both")
print(f"  its energy without the slow-down: {100*st.mean(rel):+.1f}% on average ({100*min(rel):+.1f}% to {100*max(rel):+.1f}%)")
print(f"  turn energy {st.mean(sb[k]['turn'] - sa[k]['turn'] for k in common):+.2f} J, transformation {st.mean(sb[k]['transform'] - sa[k]['transform'] for k in common):+.2f} J on average")
print(f"  its beta changes in {sum(1 for x in beta if x > 1e-9)} of {len(common)} cells, by up to {max(beta):.2f}pi")
