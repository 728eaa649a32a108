"""The learned closed-loop table of docs/experiments.md from episodes.csv files."""
import csv, math, sys
PAPER = {"wonder": ("Our full method", "0.870"), "wonder-dr": ("w/o JEPA Encoder", "0.659"),
         "wonder-no-election": ("w/o Election Module", "0.708"),
         "wonder-no-alternating": ("w/o Alternating update", "0.808"),
         "wonder-r1": ("w/o Multi-Round Negotiation", "0.784"),
         "wonder-oracle": ("(oracle world model: upper reference)", "-"), "flocking": ("Flocking", "-")}
COLS = [("Coverage Area (%)", "%.1f"), ("Mean Rate (Mbps)", "%.1f"), ("5% Edge Rate (Mbps)", "%.4f"),
        ("SINR Coverage (%)", "%.1f"), ("Mean SINR (dB)", "%.2f"), ("Jain Fairness (%)", "%.1f"),
        ("C=1 at every sync (%)", "%.1f"), ("Balanced Score", "%.4f")]
T = {10: 2.228139, 11: 2.200985}
rows = []
for p in sys.argv[1:]:
    rows += list(csv.DictReader(open(p)))
order = [m for m in PAPER if any(r["method"] == m for r in rows)]
print("| method | paper row | " + " | ".join(c for c, _ in COLS) + " | episodes | paper J |")
print("|---|---|" + "---|" * (len(COLS) + 2))
for m in order:
    mine = [r for r in rows if r["method"] == m]
    n = len(mine)
    cells = []
    for c, f in COLS:
        v = [float(r[c]) for r in mine]
        mean = sum(v) / n
        sd = math.sqrt(sum((x - mean) ** 2 for x in v) / (n - 1))
        t = 1.959964 if n >= 30 else T.get(n - 1, 2.2)
        cells.append((f % mean) + " ± " + (f % (t * sd / math.sqrt(n))))
    print(f"| `{m}` | {PAPER[m][0]} | " + " | ".join(cells) + f" | {n} | {PAPER[m][1]} |")
