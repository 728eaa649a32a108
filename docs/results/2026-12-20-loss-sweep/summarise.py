"""The loss sweep's table (docs/robustness.md, "Measured: the simulator") from the run folders
of run.sh: per method, commit rule and loss rate, over the same test episodes, the balanced
score J (mean and 95 % half-width), its paired change from the method's 0 % run, the final
connectivity C and the share of episodes with C = 1 at every synchronisation state.
With --svg FILE it also draws J (mean and 95 % interval) and the share of episodes with C = 1 at
every synchronisation state against the loss rate, one line per method and commit rule.
usage: python3 summarise.py [folder] [--svg FILE]   (default folder: this script's)"""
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

args = sys.argv[1:]
svg = None
if "--svg" in args:
    i = args.index("--svg")
    svg = args[i + 1]
    del args[i:i + 2]
folder = args[0] if args else os.path.dirname(os.path.abspath(__file__))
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

rows = []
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
    rows.append((method, rule, loss, jm, jh, sum(every) / len(every)))

def draw(path):
    """Two panels, plain SVG (no plotting library in the project's dependencies)."""
    lines = {}
    for method, rule, loss, jm, jh, every in rows:
        lines.setdefault((method, rule), []).append((loss, jm, jh, every))
    w, h, pad = 360, 240, 48
    x_of = lambda loss: pad + loss / 0.3 * (w - 2 * pad)
    js = [jm - jh for *_, jm, jh, _ in rows] + [jm + jh for *_, jm, jh, _ in rows]
    lo, hi = min(js) - 0.01, max(js) + 0.01
    panels = [("balanced score J", lambda r: r[1], lambda r: r[2], lo, hi),
              ("C = 1 at every sync (%)", lambda r: r[3], lambda r: 0.0, 0.0, 105.0)]
    colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{2 * w}" height="{h + 16 + 12 * len(lines)}" '
           'font-family="sans-serif" font-size="11">']
    for p, (title, val, err, y0, y1) in enumerate(panels):
        ox = p * w
        y_of = lambda v: h - pad + (pad - (h - pad)) * (v - y0) / (y1 - y0)
        out.append(f'<text x="{ox + w / 2}" y="16" text-anchor="middle">{title}</text>')
        out.append(f'<line x1="{ox + pad}" y1="{h - pad}" x2="{ox + w - pad}" y2="{h - pad}" stroke="black"/>')
        out.append(f'<line x1="{ox + pad}" y1="{pad}" x2="{ox + pad}" y2="{h - pad}" stroke="black"/>')
        for loss in (0.0, 0.05, 0.1, 0.2, 0.3):
            out.append(f'<text x="{ox + x_of(loss)}" y="{h - pad + 14}" text-anchor="middle">{loss * 100:.0f} %</text>')
        for v in (y0, (y0 + y1) / 2, y1):
            out.append(f'<text x="{ox + pad - 4}" y="{y_of(v) + 4}" text-anchor="end">{v:.3g}</text>')
        out.append(f'<text x="{ox + w / 2}" y="{h - pad + 30}" text-anchor="middle">link loss rate</text>')
        for k, ((method, rule), pts) in enumerate(sorted(lines.items())):
            c = colours[k % len(colours)]
            pts = sorted(pts)
            path_d = " ".join(f"{'M' if i == 0 else 'L'}{ox + x_of(r[0]):.1f},{y_of(val(r)):.1f}" for i, r in enumerate(pts))
            out.append(f'<path d="{path_d}" fill="none" stroke="{c}"/>')
            for r in pts:
                x, e = ox + x_of(r[0]), err(r)
                out.append(f'<circle cx="{x:.1f}" cy="{y_of(val(r)):.1f}" r="2.5" fill="{c}"/>')
                if e > 0:
                    out.append(f'<line x1="{x:.1f}" y1="{y_of(val(r) - e):.1f}" x2="{x:.1f}" y2="{y_of(val(r) + e):.1f}" stroke="{c}"/>')
            if p == 0:
                out.append(f'<text x="{pad + 8}" y="{h + 10 + 12 * k}" fill="{c}">{method}, {rule}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")

if svg:
    draw(svg)
