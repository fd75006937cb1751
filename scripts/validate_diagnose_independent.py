#!/usr/bin/env python3
"""Diagnose campaigns of the independent truth generator (truthgen) and write docs/validation_diagnose_independent.md.

    python scripts/validate_diagnose_independent.py                     # the default matrix
    python scripts/validate_diagnose_independent.py --hulls box100 --effects none gm_error --seeds 1
    python scripts/validate_diagnose_independent.py --reuse             # rewrite the page from existing reports
    python scripts/validate_diagnose_independent.py --found --out DIR   # diagnose every existing campaign anew
    python scripts/validate_diagnose_independent.py --basin --hulls bilge80 --effects viscous_roll_damping none
                                                        # model-basin campaigns: regular waves, 1:40, 50 Hz
    python scripts/validate_diagnose_independent.py --wave-duration-s 10800 --seeds 1 --effects none gm_error
                                                        # 3-h wave trials (cases tagged _3h)

Campaigns go to ``bags/independent/<hull>_<effect>_s<seed>_<rate>hz[_<hours>h]`` (made if missing), reports to
``bags/independent_diagnosed/``.  The diagnosis gets the recording directory only (the vessel file the
recordings carry is the twin); this script, the examiner, then reads ``truth.json`` beside each campaign
to score the answer.  Every figure on the page comes from the reports.

Scoring: the concealed effect must be the first selected (``none`` and ``trial_time_offset``: nothing
selected, and for the latter the clock-slip note on the right trial and stream); its main parameter
within 10 % of the concealed value (lever arm: of its 3 m; time offset: of its 0.8 s), or the report
saying it is not resolved to 10 % and why (``resolution`` of the candidate).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

EXPECTED = {  # truthgen effect -> (label selected first, parameter, how to read it from the candidate)
    "none": (None, None),
    "trial_time_offset": (None, None),
    "gm_error": ("gm_error", "kg_offset_m"),
    "viscous_roll_damping": ("viscous_roll_damping", "roll_quadratic_N_m_s2_rad2"),
    "roll_inertia_error": ("roll_inertia_error", "kxx_factor"),
    "sensor_lever_arm": ("sensor_lever_arm:imu_port", "offset_m"),
    "sensor_time_offset": ("sensor_time_offset:pose", "offset_s"),
    "nonlinear_restoring": ("nonlinear_restoring:gz_knuckle", "roll_stiffening_above_knuckle"),
}


def _concealed(truth):
    p = truth["parameters"]
    e = truth["effect"]
    return {"gm_error": p.get("kg_offset_m"), "viscous_roll_damping": p.get("roll_quadratic_N_m_s2_rad2"),
            "roll_inertia_error": p.get("kxx_factor"), "sensor_lever_arm": p.get("offset_m"),
            "sensor_time_offset": p.get("offset_s"), "nonlinear_restoring": p.get("gain")}.get(e)


def _score(truth, report):
    e = truth["effect"]
    label, key = EXPECTED[e]
    first = report["selected_effects"][0] if report["selected_effects"] else None
    first_label = next((c["label"] for c in report["candidates"] if c.get("kept")), None) if first else None
    out = {"first": first_label or "nothing", "right": False, "param": None, "concealed": _concealed(truth),
           "param_ok": None, "resolution": None}
    if label is None:
        out["right"] = first is None
        if e == "trial_time_offset":
            lagged = [n for n, tr in truth["trials"].items() if tr.get("pose_lag_s")]
            out["right"] = out["right"] and any(lagged[0] in n and "pose stream" in n and "slipped" in n
                                                for n in report.get("notes", []))
        return out
    cand = next((c for c in report["candidates"] if c["label"] == label), None)
    out["right"] = first_label == label
    if cand is not None and key in cand["parameters"]:
        got, sd = cand["parameters"][key], cand["uncertainty"].get(key)
        conc = out["concealed"]
        if isinstance(got, list):
            err = math.dist(got, conc)
            scale = math.hypot(*conc)
            # an axis the motions do not excite has no sd (null): it was left as the file has it
            sd = math.hypot(*[x for x in sd if x is not None]) if isinstance(sd, list) else sd
        else:
            err, scale = abs(got - conc), abs(conc)
        out.update(param=got, sd=sd, param_ok=err <= 0.1 * scale, within_1sd=(sd is not None and err <= sd))
        # what the report says of the parameter's resolution (vtwin.diagnosis.diagnose._resolution): a kept parameter
        # whose sd exceeds 10 % of its value is stated "not resolved", with the source of its sd
        res = (cand.get("resolution") or {}).get(key) if cand.get("kept") else None
        if res is not None:
            out["resolution"] = "resolved" if res["resolved"] else f"not resolved ({res['dominant_source']})"
    return out


def _rivals(report) -> list:
    """Round-1 effects kept beside the first but not selected (alternatives the rule let through), with score."""
    r1 = [c for c in report["candidates"] if c.get("kept") and c.get("round", 1) == 1]
    return [f"{c['label']} ({c['score']:.3f} vs {r1[0]['score']:.3f})" for c in r1[1:]]


def _weakest_fold(report):
    """The smallest held-out fold score of the first kept effect (the selection rule asks >= min_score / 2)."""
    c = next((c for c in report["candidates"] if c.get("kept")), None)
    fs = (c or {}).get("held_out", {}).get("fold_scores") or []
    return min(fs) if fs else None


def _also_kept(report) -> list:
    """Effects selected after the first (later rounds, on top of it), as 'label (parameter = value)'."""
    kept = [c for c in report["candidates"] if c.get("kept") and c.get("round", 1) > 1]
    out = []
    for c in kept:
        par = {k: v for k, v in c["parameters"].items() if isinstance(v, (int, float)) and k != "total_offset_s"}
        k, v = next(iter(par.items()), ("", None))
        out.append(f"{c['label']} ({k} = {v:.3g})" if v is not None else c["label"])
    return out


def imu_filter_delay_s(rate_hz: float, period_s: float) -> float:
    """Group delay of truthgen's IMU anti-alias filter (2nd-order Butterworth at 0.4 of the sample rate,
    run on the integrator's fine step, so nearly analog) at the roll period: what an IMU lags the motion
    by, and so what a pose clock offset measured against the IMUs lacks."""
    from scipy.signal import butter, freqs

    b, a = butter(2, 2 * math.pi * 0.4 * rate_hz, analog=True)
    w0 = 2 * math.pi / period_s
    w = np.array([0.999 * w0, 1.001 * w0])
    ph = np.unwrap(np.angle(freqs(b, a, worN=w)[1]))
    return float(-(ph[1] - ph[0]) / (w[1] - w[0]))


def _case_dir(root, hull, effect, seed, rate, basin=False, wave_duration_s=1200.0):
    """A campaign's directory; wave trials of other than 20 min are tagged with their length (``_3h``)."""
    tag = "" if basin or wave_duration_s == 1200.0 else f"_{wave_duration_s / 3600:g}h"
    return root / f"{hull}{'_basin' if basin else ''}_{effect}_s{seed}_{rate:g}hz{tag}"


def main(argv=None) -> int:
    from truthgen.campaign import EFFECTS, HULLS, CampaignSpec, make_campaign

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--hulls", nargs="+", default=sorted(HULLS))
    ap.add_argument("--effects", nargs="+", default=list(EFFECTS))
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--rates-hz", type=float, nargs="+", default=[10.0, 20.0, 50.0],
                    help="one rate per seed, cycled")
    ap.add_argument("--wave-duration-s", type=float, default=1200.0)
    ap.add_argument("--bags", type=Path, default=ROOT / "bags" / "independent")
    ap.add_argument("--out", type=Path, default=ROOT / "bags" / "independent_diagnosed")
    ap.add_argument("--page", type=Path, default=ROOT / "docs" / "validation_diagnose_independent.md")
    ap.add_argument("--reuse", action="store_true", help="write the page from the reports in --out, run nothing")
    ap.add_argument("--found", action="store_true",
                    help="every campaign in --bags (any kind, seed, rate or duration) instead of the matrix; "
                         "diagnose those without a report in --out")
    ap.add_argument("--basin", action="store_true",
                    help="model-basin campaigns (truthgen --basin): decays and regular beam waves around the roll "
                         "resonance, records at model scale --scale, --basin-rate-hz")
    ap.add_argument("--scale", type=float, default=40.0)
    ap.add_argument("--basin-rate-hz", type=float, default=50.0)
    ap.add_argument("--basin-wave-duration-s", type=float, default=600.0)
    a = ap.parse_args(argv)
    rows = []
    if a.reuse or a.found:  # every campaign found (any kind, seed, rate or duration), in name order
        todo = []
        for t in sorted(a.bags.glob("*/truth.json")):
            tr = json.loads(t.read_text())
            todo.append((bool(tr.get("basin")), tr["hull"], tr["effect"], int(tr["seed"]), float(tr["rate_hz"]),
                         float(tr.get("wave_duration_s", 1200.0)), t.parent.name))
        todo.sort(key=lambda x: (x[0], x[5], x[1], EFFECTS.index(x[2]) if x[2] in EFFECTS else 99, x[3]))
    else:
        todo = [(a.basin, hull, effect, seed,
                 a.basin_rate_hz if a.basin else a.rates_hz[(seed - 1) % len(a.rates_hz)],
                 a.basin_wave_duration_s if a.basin else a.wave_duration_s, None)
                for hull, effect, seed in itertools.product(a.hulls, a.effects, range(1, a.seeds + 1))]
    for basin, hull, effect, seed, rate, dur, name in todo:
        case = a.bags / name if name else _case_dir(a.bags, hull, effect, seed, rate, basin, dur)
        out = a.out / case.name
        if not (case / "truth.json").exists():
            if a.reuse or a.found:
                continue
            if basin:
                spec = CampaignSpec(hull=hull, effect=effect, rate_hz=rate, seed=seed, basin=True,
                                    scale=a.scale, wave_duration_s=dur)
            else:
                spec = CampaignSpec(hull=hull, effect=effect, rate_hz=rate, seed=seed,
                                    wave_duration_s=dur, white_noise=(seed % 2 == 0))
            make_campaign(spec, case)
        if not (out / "report.json").exists() and not a.reuse:
            t0 = time.perf_counter()
            subprocess.run([str(ROOT / "vtwin"), "diagnose", "--recorded", str(case), "--out", str(out),
                            "--no-plots", "--no-rrd", "--no-baseline"], check=False,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            (out / "elapsed_s.txt").write_text(f"{time.perf_counter() - t0:.1f}\n") if out.exists() else None
        if not (out / "report.json").exists():
            rows.append({"case": case.name, "hull": hull, "effect": effect, "error": "no report"})
            continue
        truth = json.loads((case / "truth.json").read_text())
        rep = json.loads((out / "report.json").read_text())
        el = (out / "elapsed_s.txt").read_text().strip() if (out / "elapsed_s.txt").exists() else "?"
        rows.append({"case": case.name, "hull": hull, "effect": effect, "seed": seed, "rate_hz": rate, "basin": basin,
                     "white_noise": truth.get("white_noise"), "elapsed_s": el, "wave_duration_s": dur,
                     "rivals": _rivals(rep),
                     "residual": (rep.get("fit", {}).get("residual") or {}),
                     "roll_period_s": truth.get("roll_natural_period_s"), "also_kept": _also_kept(rep),
                     "weakest_fold": _weakest_fold(rep),
                     **_score(truth, rep)})
        print(json.dumps({k: v for k, v in rows[-1].items() if k != "residual"}, default=str), flush=True)
    write_page(a.page, rows)
    return 0


def write_page(path: Path, rows: list) -> None:
    lines = ["# Diagnosis on recordings of an independent simulator (truthgen)", "",
             "Generated by `scripts/validate_diagnose_independent.py`; do not edit by hand.  The recordings are",
             "made by `truthgen` (its own mesh and BEM settings, Cummins by direct convolution and Newmark, its own",
             "sensor model; decays held 5-20 s before release, some pushed; beam seas stated `coming_from`; probes",
             "25 m off each side, positions in `/trial`).  `tests/test_truthgen.py` checks that it shares no code",
             "with the twin.", ""]
    if any(r.get("basin") for r in rows):
        lines += ["Cases named `*_basin_*` are model-basin campaigns (`truthgen.campaign --basin`): the same decays and",
                  "regular beam waves at 0.8-1.25 of the roll natural frequency, their amplitude set for a nominal",
                  "linear resonant roll of 5 deg; probes upwave, abeam off the bow and downwave, one to two beams from",
                  "the model; every record at model scale 1:40 and 50 Hz, `/trial scale` saying so.", ""]
    ok = [r for r in rows if "error" not in r]
    eff = sorted({r["effect"] for r in ok})
    firsts = sorted({r["first"] for r in ok})
    lines += ["## Confusion matrix (first selected effect, all hulls, seeds and rates)", "",
              "| concealed \\ first selected | " + " | ".join(firsts) + " | right |",
              "|---|" + "---|" * (len(firsts) + 1)]
    for e in eff:
        rs = [r for r in ok if r["effect"] == e]
        lines.append(f"| {e} | " + " | ".join(str(sum(r['first'] == f for r in rs)) for f in firsts)
                     + f" | {sum(r['right'] for r in rs)}/{len(rs)} |")
    ctrl = [r for r in ok if r["effect"] == "none"]
    if ctrl:
        fd = sum(r["first"] != "nothing" for r in ctrl)
        lines += ["", f"Controls: {fd} of {len(ctrl)} selected an effect (false-discovery rate "
                      f"{100 * fd / len(ctrl):.0f} %)."]
    tot = [r for r in ok if r["effect"] not in ("none",)]
    if tot:
        lines.append(f"Concealed effect first selected (or, for `trial_time_offset`, found and moved back): "
                     f"{sum(r['right'] for r in tot)} of {len(tot)}.")
    cov = [r for r in ok if r.get("within_1sd") is not None]
    if cov:
        lines.append(f"Fitted parameter within 1 sd of the concealed value: {sum(bool(r['within_1sd']) for r in cov)} "
                     f"of {len(cov)} (a Gaussian sd would hold about two thirds); within 10 %: "
                     f"{sum(bool(r['param_ok']) for r in cov)} of {len(cov)}.")
        sel = [r for r in cov if r["right"]]
        stated = [r for r in sel if not r["param_ok"] and (r.get("resolution") or "").startswith("not resolved")]
        silent = [r for r in sel if not r["param_ok"] and r not in stated]
        false_alarm = [r for r in sel if r["param_ok"] and (r.get("resolution") or "").startswith("not resolved")]
        lines.append(f"Of the {len(sel)} cases whose concealed effect was selected first: "
                     f"{len(sel) - len(stated) - len(silent)} "
                     f"within 10 %, {len(stated)} outside it with the report saying the parameter is not resolved to "
                     f"10 % and why (its sd, and the source that dominates it: `vtwin.diagnosis.diagnose._resolution`), "
                     f"{len(silent)} outside it without such a statement"
                     + (f" ({', '.join(r['case'] for r in silent)})" if silent else "")
                     + f"; {len(false_alarm)} within 10 % yet stated not resolved (the sd is the resolution, not the "
                       "error).")
    lagged = [r for r in ok if r["effect"] == "sensor_time_offset" and r.get("param") is not None]
    if any("sensor_time_offset:pose" in a for r in ok for a in r.get("also_kept") or []):
        lines += ["", "A `sensor_time_offset:pose` kept after the concealed effect is the IMUs' filter delay (below): "
                  "the pose is not filtered, so it leads the IMUs by that much in the data; the twin, told nothing "
                  "of the filter, sees it as a pose clock."]
    if lagged:
        lines += ["", "A pose clock offset is measured against the IMUs, which truthgen filters (2nd-order "
                  "Butterworth at 0.4 of the rate) and the pose not; their group delay at the roll period is part "
                  "of the lag, not of the clock:", "",
                  "| case | concealed s | IMU filter delay s | concealed - delay s | recovered s | sd s |",
                  "|---|---|---|---|---|---|"]
        for r in lagged:
            d = imu_filter_delay_s(r["rate_hz"], r.get("roll_period_s") or 10.0)
            lines.append(f"| {r['case']} | {r['concealed']:.3f} | {d:.4f} | {r['concealed'] - d:.3f} | "
                         f"{r['param']:.4f} | {r['sd']:.4f} |")
    lines += ["", "## Every case", "",
              "| case | rate Hz | wave trials s | white noise | first selected | right | concealed | recovered +- sd "
              "| within 10 % | within 1 sd | resolution stated | weakest fold | round-1 rival kept (score) "
              "| also selected | explained (residual test) | s |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def f(v):
        if v is None:
            return "-"
        if isinstance(v, float):
            return f"{v:.4g}"
        if isinstance(v, list):
            return "[" + ", ".join(f"{x:.3g}" for x in v) + "]"
        return str(v)
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['case']} | | | | {r['error']} | | | | | | | | | | | |")
            continue
        res = r.get("residual") or {}
        expl = "-" if not res else ("yes" if res.get("explained") else
                                    f"no ({res.get('unexplained_entries')}/{res.get('entries')})")
        rec = "-" if r.get("param") is None else f"{f(r['param'])} +- {f(r.get('sd'))}"
        lines.append(f"| {r['case']} | {r['rate_hz']:g} | {r.get('wave_duration_s', 1200.0):g} | {r['white_noise']} | "
                     f"{r['first']} | {r['right']} | "
                     f"{f(r['concealed'])} | {rec} | {f(r['param_ok'])} | {f(r.get('within_1sd'))} | "
                     f"{r.get('resolution') or '-'} | {f(r.get('weakest_fold'))} | "
                     f"{'; '.join(r.get('rivals') or []) or '-'} | "
                     f"{'; '.join(r.get('also_kept') or []) or '-'} | {expl} | "
                     f"{r['elapsed_s']} |")
    path.write_text("\n".join(lines) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    sys.exit(main())
