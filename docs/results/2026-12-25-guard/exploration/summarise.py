"""The table of README.md: each variant's wonder-oracle-onboard episodes paired, by scene,
against the anchored guard's (../anchored/oracle-onboard-s0/). Run from this folder:
python3 summarise.py"""
import csv, math

# Student t critical values (two-sided 95 %) for 1..10 degrees of freedom, as paired.py.
T = [12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157,
     2.228139]


def episodes(path):
    return {e["scene"]: e for e in csv.DictReader(open(path)) if e["method"] == "wonder-oracle-onboard"}


base = episodes("../anchored/oracle-onboard-s0/episodes.csv")
print("| variant | J | paired change | C = 1 throughout |")
print("|---|---|---|---|")
for v in ["noroot", "nochild", "noup"]:
    rows = episodes(f"{v}/episodes.csv")
    d = [float(e["Balanced Score"]) - float(base[s]["Balanced Score"]) for s, e in rows.items()]
    n = len(d)
    m = sum(d) / n
    h = T[n - 2] * math.sqrt(sum((x - m) ** 2 for x in d) / (n - 1)) / math.sqrt(n)
    j = sum(float(e["Balanced Score"]) for e in rows.values()) / n
    c1 = sum(float(e["C=1 at every sync (%)"]) == 100.0 for e in rows.values())
    print(f"| `{v}` | {j:.4f} | {m:+.4f} ± {h:.4f} | {c1} / {n} |")
