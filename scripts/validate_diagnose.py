#!/usr/bin/env python3
"""Run ``vtwin diagnose`` on every concealed-effect campaign and write docs/validation_diagnose.md.

    python scripts/validate_diagnose.py                 # bags/concealed -> bags/diagnosed, docs page
    python scripts/validate_diagnose.py --jobs 2        # two cases at a time
    python scripts/validate_diagnose.py --reuse         # rewrite the page from existing reports (no runs)
    python scripts/validate_diagnose.py --seeds 0 1 2   # sensor-noise seeds: bags/concealed[_s<seed>]
    python scripts/validate_diagnose.py --seeds 0 1 2 --only 1:dual_draft_6efdcee9 2:all
                                                        # run these (seed:case), reuse the others' reports

The campaigns are made by scripts/make_concealed_bags.py if missing.  The diagnosis gets the
recording directory and the twin's name only; this script (the examiner) then reads the truth file
beside each case to score the answer.  Every figure on the page comes from the reports.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _fmt(v, nd=4):
    if isinstance(v, float):
        return f"{v:.{nd}g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x, 3) for x in v) + "]"
    return str(v)


def _param_row(effect, truth, cand):
    """(parameter, concealed, recovered +- sd) of the effect's main parameter."""
    tp = truth.get("parameters", {})
    if cand is None:
        return "-", "-", "-"
    p, u = cand["parameters"], cand["uncertainty"]
    if effect == "gm_error":
        return "kg_offset_m", _fmt(tp.get("kg_offset_m")), f"{_fmt(p['kg_offset_m'])} +- {_fmt(u['kg_offset_m'], 2)}"
    if effect == "viscous_roll_damping":
        k = "roll_quadratic_N_m_s2_rad2"
        return k, _fmt(tp.get(k)), f"{_fmt(p[k])} +- {_fmt(u[k], 2)}"
    if effect == "trapped_fluid":
        k = "opening_fraction_of_well_area"
        return k, _fmt(tp.get(k)), f"{_fmt(p[k])} +- {_fmt(u.get(k), 2)}"
    if effect == "sensor_lever_arm":
        return (f"offset_m of {tp.get('point')}", _fmt(tp.get("offset_m")),
                f"{p.get('point')}: {_fmt(p['offset_m'])} +- {_fmt(u['offset_m'])}")
    if effect == "sensor_time_offset":
        # truth files before issue 15 named the recorded channel ("imu/<point>") and its delay_s
        sensor = tp.get("sensor", str(tp.get("channel", "")).rpartition("/")[2])
        return (f"delay of {sensor}", _fmt(tp.get("offset_s", tp.get("delay_s"))),
                f"{p.get('sensor')}: {_fmt(p['offset_s'])} +- {_fmt(u['offset_s'], 2)} s")
    return "(none)", "-", "-"


def _resolution_cell(cand, pname) -> str:
    """What the report says of the main parameter's resolution (vtwin.diagnosis.diagnose._resolution), kept effects only."""
    if cand is None or not cand.get("kept"):
        return "-"
    key = pname.split(" ")[0]  # "offset_m of P3_..." -> offset_m
    res = (cand.get("resolution") or {}).get(key)
    if res is None:
        return "-"
    return "resolved" if res["resolved"] else f"not resolved ({res['dominant_source']})"


def _dirs(a, seed: int) -> tuple[Path, Path]:
    """(campaign directory, report directory) of a seed: seed 0 the defaults, others ``<name>_s<seed>``."""
    if seed == 0:
        return a.bags, a.out
    return a.bags.with_name(f"{a.bags.name}_s{seed}"), a.out.with_name(f"{a.out.name}_s{seed}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bags", type=Path, default=ROOT / "bags" / "concealed")
    ap.add_argument("--out", type=Path, default=ROOT / "bags" / "diagnosed")
    ap.add_argument("--doc", type=Path, default=ROOT / "docs" / "validation_diagnose.md")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0],
                    help="seeds of the sensor noise and biases (make_concealed_bags.py --seed); default 0")
    ap.add_argument("--reuse", action="store_true", help="write the page from the reports in --out, run nothing")
    ap.add_argument("--only", nargs="+", default=None, metavar="SEED:CASE",
                    help="run only these cases (CASE 'all': every case of that seed); the others' reports are reused")
    a = ap.parse_args(argv)
    only = None if a.only is None else {tuple(x.split(":", 1)) for x in a.only}
    if only is not None and any(len(x) != 2 for x in only):
        ap.error("--only takes SEED:CASE items, e.g. 1:dual_draft_6efdcee9 or 2:all")
    cases = []  # (seed, case dir, report dir)
    for seed in a.seeds:
        bags, out = _dirs(a, seed)
        if not bags.exists() or not any(bags.glob("*.truth.json")):
            subprocess.run([sys.executable, str(ROOT / "scripts" / "make_concealed_bags.py"), "--out", str(bags),
                            "--seed", str(seed)], check=True)
        cases += [(seed, p.with_name(p.name[:-len(".truth.json")]), out) for p in sorted(bags.glob("*.truth.json"))]

    def run(item):
        seed, case_dir, out_dir = item
        out = out_dir / case_dir.name
        if a.reuse or (only is not None and (str(seed), case_dir.name) not in only
                                  and (str(seed), "all") not in only):
            return
        vessel = case_dir.name.rsplit("_", 1)[0]
        subprocess.run([str(ROOT / "vtwin"), "diagnose", "--twin", vessel, "--recorded", str(case_dir), "--out",
                        str(out), "--quiet", "--no-rrd"], check=True)
    with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as ex:
        list(ex.map(run, cases))
    rows, missing = [], []
    for seed, case_dir, out_dir in cases:
        if not (out_dir / case_dir.name / "report.json").exists():  # --reuse of a cut-short run
            missing.append(f"{case_dir.name} (seed {seed})")
            continue
        truth = json.loads(case_dir.with_name(case_dir.name + ".truth.json").read_text())
        rep = json.loads((out_dir / case_dir.name / "report.json").read_text())
        eff = truth["effect"]
        r1 = [c for c in rep["candidates"] if c["round"] == 1]
        kept = [c for c in r1 if c["kept"]]
        rank = next((i + 1 for i, c in enumerate(r1) if c["effect"] == eff), None)
        cand = next((c for c in r1 if c["effect"] == eff), None)
        pname, conc, rec = _param_row(eff, truth, cand)
        fb, fa = rep["fit"]["before"], rep["fit"]["after"]
        roll = (f"{fb['roll']:.3f} -> {fa['roll']:.3f}" if fb.get("roll") is not None and fa.get("roll") is not None
                else "-")
        sb = rep.get("baseline_sindy") or {}
        sindy = (f"{sb.get('implied_effect', '-')} ({', '.join(f'{k} {v:.3f}' for k, v in (sb.get('nrmse_test') or {}).items() if v is not None)})"
                 if "implied_effect" in sb else f"failed: {sb.get('error', '-')}")
        rows.append({"case": truth.get("case", case_dir.name), "dir": case_dir.name, "seed": seed, "concealed": eff,
                     "selected": ", ".join(rep["selected_effects"]) or "none",
                     "first": kept[0]["effect"] if kept else "none", "rank": rank,
                     "score": cand["score"] if cand else None, "param": pname, "conc": conc, "rec": rec,
                     "resolution": _resolution_cell(cand, pname),
                     "roll": roll, "sindy": sindy, "time": rep.get("timings_s", {}).get("total")})
    ok = sum(1 for r in rows if (r["selected"].split(", ")[0] == r["concealed"])
             or (r["concealed"] == "none" and r["selected"] == "none"))
    effs = sorted({r["concealed"] for r in rows})
    firsts = sorted({r["first"] for r in rows})
    lines = [
        "# Validation: `vtwin diagnose` on concealed-effect campaigns",
        "",
        "Generated by `scripts/validate_diagnose.py` from the reports of `vtwin diagnose` on the campaigns of "
        "`scripts/make_concealed_bags.py` (full mode: roll decays at three heels, a white-noise test and "
        "irregular seas at three Hs, 1800 s each, 20 Hz, sensor noise and biases).  The tool was given the "
        "recording directory and the twin's name; the truth files were read afterwards by the script.  Do not "
        "edit by hand.",
        "",
        f"**{ok} of {len(rows)} cases** (sensor-noise seeds {', '.join(str(x) for x in a.seeds)}): the concealed "
        "effect is the first effect selected (control: nothing selected).",
        "",
        *([f"Not diagnosed (the run was cut short; `--reuse` wrote the page from the reports there were): "
           f"{', '.join(missing)}.", ""] if missing else []),
        "## Confusion matrix (first selected effect, all seeds)",
        "",
        "| concealed \\ first selected | " + " | ".join(firsts) + " | right |",
        "|---|" + "---|" * (len(firsts) + 1),
        *[f"| {e} | " + " | ".join(str(sum(1 for r in rows if r["concealed"] == e and r["first"] == f)) for f in firsts)
          + f" | {sum(1 for r in rows if r['concealed'] == e and r['first'] == e)}"
          f"/{sum(1 for r in rows if r['concealed'] == e)} |" for e in effs],
        "",
        f"Control: {sum(1 for r in rows if r['concealed'] == 'none' and r['first'] != 'none')} of "
        f"{sum(1 for r in rows if r['concealed'] == 'none')} selected an effect.",
        "",
        "## Every case",
        "",
        "| case | seed | concealed | selected | rank of the concealed effect (round 1) | held-out score | parameter | "
        "concealed value | recovered (+- sd) | resolution stated | roll nrmse before -> after | PySINDy baseline: "
        "implies (test roll nrmse) | diagnosis wall time s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        sc = f"{r['score']:.3f}" if r["score"] is not None else "-"
        tm = f"{r['time']:.0f}" if r["time"] else "-"
        lines.append(f"| {r['case']} (`{r['dir']}`) | {r['seed']} | {r['concealed']} | {r['selected']} | {r['rank'] or '-'} | {sc} "
                     f"| {r['param']} | {r['conc']} | {r['rec']} | {r['resolution']} | {r['roll']} | {r['sindy']} "
                     f"| {tm} |")
    lines += [
        "",
        "Held-out score: the share of the twin's excess misfit (above the noise floor) on the channels the effect "
        "can change that the effect removes on trials it was not fitted to (two-fold cross-validation across "
        "trials; `docs/diagnose.md`).  The uncertainties are the larger of the Gauss-Newton ones with an "
        "AR(1) correction and the leave-one-trial-out jackknife, floored by half the difference of the two folds' "
        "estimates; compare them with the recovered-minus-"
        "concealed differences in the table: where the difference is several standard deviations the stated "
        "uncertainty is optimistic.  \"Resolution stated\": what the report says of the parameter (a kept "
        "parameter whose sd exceeds 10 % of its value is stated not resolved, with the source that dominates "
        "its sd; `docs/diagnose.md`).",
        "",
        "The PySINDy column is the generic-discovery baseline on the same roll data (decays and wave trials of one "
        "fold, tested on the other fold's trials by simulating the identified equation).  A 2-state SINDy model "
        "cannot hold an extra fluid degree of freedom, a sensor's clock or position, or tell GM from inertia.",
    ]
    a.doc.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote {a.doc}: {ok}/{len(rows)} cases right")
    return 0


if __name__ == "__main__":
    sys.exit(main())
