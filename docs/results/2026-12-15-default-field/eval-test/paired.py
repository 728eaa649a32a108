"""Paired differences of the balanced score over the same (scene, seed) episodes.
usage: paired.py REF_METHOD NEW_FILES... [-- OLD_FILES...]
Prints REF minus every other method (mean ± 95 % half-width, how often REF is higher) over the
new files, and, when old files follow `--`, every method's J in old and new with the paired change."""
import csv, json, math, sys

def load(paths):
    out = {}
    for p in paths:
        if p.endswith(".json"):
            eps = json.load(open(p))["episodes"]
        else:
            eps = list(csv.DictReader(open(p)))
        for e in eps:
            out[(e["method"], e["scene"], str(e["seed"]))] = float(e["Balanced Score"])
    return out

# Student t critical values (two-sided 95 %) for 1..28 degrees of freedom, as merge_eval.py
# and diagnostics::critical_value_95; the normal quantile from 30 episodes on.
T = [12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157,
     2.228139, 2.200985, 2.178813, 2.160369, 2.144787, 2.131450, 2.119905, 2.109816, 2.100922,
     2.093024, 2.085963, 2.079614, 2.073873, 2.068658, 2.063899, 2.059539, 2.055529, 2.051831,
     2.048407]

def ci(v):
    n = len(v)
    m = sum(v) / n
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (n - 1)) if n > 1 else float("nan")
    t = 1.959964 if n >= 30 else T[n - 2]
    return m, t * sd / math.sqrt(n)

args = sys.argv[1:]
ref = args.pop(0)
old_paths = []
if "--" in args:
    i = args.index("--")
    args, old_paths = args[:i], args[i + 1:]
new = load(args)
methods = []
for k in new:
    if k[0] not in methods:
        methods.append(k[0])
print(f"| `{ref}` − | ΔJ | `{ref}` higher | episodes |")
print("|---|---|---|---|")
for m in methods:
    if m == ref:
        continue
    d = [new[(ref, s, e)] - new[(m, s, e)] for (mm, s, e) in new if mm == m and (ref, s, e) in new]
    if not d:
        continue
    mean, h = ci(d)
    print(f"| `{m}` | {mean:+.4f} ± {h:.4f} | {sum(x > 0 for x in d)} / {len(d)} | {len(d)} |")
if old_paths:
    old = load(old_paths)
    print()
    print("| method | J first-order | J default | paired change | episodes |")
    print("|---|---|---|---|---|")
    for m in methods:
        keys = [k for k in new if k[0] == m and k in old]
        if not keys:
            continue
        a, ha = ci([old[k] for k in keys])
        b, hb = ci([new[k] for k in keys])
        c, hc = ci([new[k] - old[k] for k in keys])
        print(f"| `{m}` | {a:.4f} ± {ha:.4f} | {b:.4f} ± {hb:.4f} | {c:+.4f} ± {hc:.4f} | {len(keys)} |")
