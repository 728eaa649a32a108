"""Merges the episodes.csv of several `wonder eval` runs (disjoint seeds or methods) into the
table `wonder eval` would print for their union: mean ± 95 % half-width per method and column,
the half-width with the same critical values as diagnostics::critical_value_95."""
import csv, math, sys
T = [12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157,
     2.228139, 2.200985, 2.178813, 2.160369, 2.144787, 2.131450, 2.119905, 2.109816, 2.100922,
     2.093024, 2.085963, 2.079614, 2.073873, 2.068658, 2.063899, 2.059539, 2.055529, 2.051831,
     2.048407]
FORMAT = {"5% Edge Rate (Mbps)": "%.4f", "Mean SINR (dB)": "%.2f", "Mean Interference (dBm)": "%.2f",
          "Balanced Score": "%.4f"}
rows, header = [], None
import json
for path in sys.argv[1:]:
    if path.endswith(".json"):  # table.json: its episodes, columns in table order
        d = json.load(open(path))
        header = ["Coverage Area (%)", "Mean Rate (Mbps)", "5% Edge Rate (Mbps)",
                  "SINR Coverage (%)", "Mean SINR (dB)", "Mean Interference (dBm)",
                  "Norm. Interference (%)", "Jain Fairness (%)", "Connectivity (%)",
                  "C=1 at every sync (%)", "Balanced Score"]
        rows += [{k: str(v) for k, v in e.items()} for e in d["episodes"]]
        continue
    with open(path) as f:
        r = csv.DictReader(f)
        header = [c for c in r.fieldnames if c not in ("scene", "seed", "method", "seconds")]
        rows += list(r)
order = []
for r in rows:
    if r["method"] not in order:
        order.append(r["method"])
print("| Method | " + " | ".join(header) + " | episodes | s/episode |")
print("|---|" + "---|" * (len(header) + 2))
for m in order:
    mine = [r for r in rows if r["method"] == m]
    n = len(mine)
    cells = []
    for c in header:
        v = [float(r[c]) for r in mine]
        mean = sum(v) / n
        sd = math.sqrt(sum((x - mean) ** 2 for x in v) / (n - 1)) if n > 1 else float("nan")
        t = 1.959964 if n >= 30 else T[n - 2]
        f = FORMAT.get(c, "%.1f")
        cells.append((f % mean) + " ± " + (f % (t * sd / math.sqrt(n))))
    timed = [float(r["seconds"]) for r in mine if r.get("seconds") not in (None, "")]
    secs = sum(timed) / len(timed) if timed else float("nan")
    print("| " + m + " | " + " | ".join(cells) + " | %d | %.1f |" % (n, secs))
