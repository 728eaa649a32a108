"""Union of episodes.csv files, one row per (scene, seed, method): the first file that has it."""
import csv, sys
out, seen, header = [], set(), None
for p in sys.argv[2:]:
    r = csv.DictReader(open(p))
    header = header or r.fieldnames
    for row in r:
        k = (row["scene"], row["seed"], row["method"])
        if k not in seen:
            seen.add(k)
            out.append(row)
w = csv.DictWriter(open(sys.argv[1], "w", newline=""), fieldnames=header)
w.writeheader()
w.writerows(out)
print(len(out), "episodes")
