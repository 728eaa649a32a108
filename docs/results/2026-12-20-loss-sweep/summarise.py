"""The loss sweep's table (docs/robustness.md, "Measured: the simulator") from the run folders
of run.sh: per method, commit rule and loss rate, over the same test episodes, the balanced
score J (mean and 95 % half-width), its paired change from the method's 0 % run, the final
connectivity C and the share of episodes with C = 1 at every synchronisation state.
usage: python3 summarise.py [folder]   (default: this script's folder)"""
import json, math, os, sys

# Student t critical values (two-sided 95 %) for 1..28 degrees of freedom, as
# diagnostics::critical_value_95; the normal quantile from 30 values on.
T = [12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157,
     2.228139, 2.200985, 2.178813, 2.160369, 2.144787, 2.131450, 2.119905, 2.109816, 2.100922,
     2.093024, 2.085963, 2.079614, 2.073873, 2.068658, 2.063899, 2.059539, 2.055529, 2.051831,
     2.048407]

def ci(v):
    n = len(v)
    m = sum(v) / n
    if n < 2:
        return m, float("nan")
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (n - 1))
    t = 1.959964 if n >= 30 else T[n - 2]
    return m, t * sd / math.sqrt(n)

folder = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
runs = {}
for name in sorted(os.listdir(folder)):
    path = os.path.join(folder, name, "episodes.jsonl")
    if not os.path.isfile(path):
        continue
    method, rule, loss = name.rsplit("-", 2)
    eps = [json.loads(line) for line in open(path)]
    if not eps:
        continue  # a run that has not finished an episode yet
    runs[(method, rule, float(loss))] = {(e["scene"], e["seed"]): e for e in eps}

def baseline(method):
    # At 0 % loss both rules give the same plans (tested), so either rule's 0 % run serves.
    for rule in ("every_ballot", "silent_consent"):
        if (method, rule, 0.0) in runs:
            return runs[(method, rule, 0.0)]
    return None

print("| method | commit rule | loss | episodes | J | J - J(0 %), paired | C (%) | C = 1 at every sync (%) |")
print("|---|---|---|---|---|---|---|---|")
for (method, rule, loss), eps in sorted(runs.items()):
    j = [e["Balanced Score"] for e in eps.values()]
    c = [e["Connectivity (%)"] for e in eps.values()]
    every = [e["C=1 at every sync (%)"] for e in eps.values()]
    jm, jh = ci(j)
    cm, ch = ci(c)
    base = baseline(method)
    paired = "-"
    if base is not None and loss > 0.0:
        keys = sorted(set(eps) & set(base))
        if keys:
            dm, dh = ci([eps[k]["Balanced Score"] - base[k]["Balanced Score"] for k in keys])
            paired = f"{dm:+.4f} ± {dh:.4f} ({len(keys)})"
    print(f"| {method} | {rule} | {loss * 100:.0f} % | {len(j)} | {jm:.4f} ± {jh:.4f} | {paired} "
          f"| {cm:.1f} ± {ch:.1f} | {sum(every) / len(every):.1f} |")
