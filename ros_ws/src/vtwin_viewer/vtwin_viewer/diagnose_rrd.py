"""Rerun ``.rrd`` of ``vtwin diagnose``: recording, twin before and twin after on one timeline.

Entity tree::

    /summary                               static TextDocument (markdown): the diagnosis summary
    /<trial>/<channel...>/recorded         Scalars: the recording
    /<trial>/<channel...>/before           Scalars: the twin before adding the effect
    /<trial>/<channel...>/after            Scalars: the twin after adding it

A channel name containing ``/`` (``P3_fwd_jacking_guide/acc_z``) becomes sub-paths; every part is
escaped with ``rr.escape_entity_path_part`` (as :mod:`vtwin_viewer.viewer` does), so spaces or other
characters need no care. Values are logged as given (the caller's units: the CLI passes SI or the
unit named in the channel).

Time: one timeline, ``trial_time`` (a duration, s), the time of each sample in its trial as given.
Series names and colours are static ``SeriesLines``: recorded light grey (the viewer's dark-theme
counterpart of the black used in :mod:`vtwin.diagnosis.diagnose_plots`), before red, after blue (tab:red,
tab:blue). Each series is written with one ``send_columns`` call, to a ``RecordingStream`` saved to
the file (no global stream, no network).
"""

from __future__ import annotations

import json
import math
import time
import uuid
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from vtwin_viewer.viewer import ViewerError

__all__ = ["TIMELINE", "SERIES", "DiagnoseRrdError", "write_diagnosis_rrd", "summary_markdown", "entity_path",
           "diagnosis_blueprint"]

TIMELINE = "trial_time"
# series key -> (legend name, RGB)
SERIES = {
    "recorded": ("recorded", (230, 230, 230)),
    "before": ("twin before", (214, 39, 40)),
    "after": ("twin after", (31, 119, 180)),
}


class DiagnoseRrdError(ViewerError, ValueError):
    """The runs handed to :func:`write_diagnosis_rrd` are malformed."""


def _part(name) -> str:
    return rr.escape_entity_path_part(str(name))


def entity_path(trial: str, channel: str, series: str | None = None) -> str:
    """``/<trial>/<channel parts...>[/<series>]``, each part escaped; empty parts of the channel dropped."""
    parts = [_part(trial)] + [_part(p) for p in str(channel).split("/") if p]
    if series is not None:
        parts.append(_part(series))
    return "/" + "/".join(parts)


def _cell(v) -> str:
    if isinstance(v, float):
        return "-" if not math.isfinite(v) else f"{v:.4g}"
    if isinstance(v, (np.floating, np.integer)):
        return _cell(float(v)) if isinstance(v, np.floating) else str(int(v))
    return str(v).replace("|", "\\|").replace("\n", " ")


def _scalar(v) -> bool:
    return v is None or isinstance(v, (str, int, float, bool, np.floating, np.integer))


def summary_markdown(summary, *, title: str = "Diagnosis") -> str:
    """Markdown of a summary dict.

    A string is returned as is. In a dict, a string value becomes a section (``## key``), a dict of
    scalars a two-column table, a dict of dicts of scalars a table (rows = keys, columns = the union
    of the inner keys), scalars at the top level a leading key/value table, anything else a JSON block.
    """
    if isinstance(summary, str):
        return summary
    if not isinstance(summary, dict):
        raise DiagnoseRrdError(f"summary is a {type(summary).__name__}; pass a dict or a markdown string")
    out = [f"# {title}", ""]
    top = {k: v for k, v in summary.items() if _scalar(v)}
    if top:
        out += ["| | |", "|---|---|"] + [f"| {_cell(k)} | {_cell(v)} |" for k, v in top.items()] + [""]
    for key, v in summary.items():
        if _scalar(v) and not isinstance(v, str):
            continue
        if isinstance(v, str):
            if key in top and "\n" not in v:
                continue
            out += [f"## {key}", "", v, ""]
        elif isinstance(v, dict) and v and all(_scalar(x) for x in v.values()):
            out += [f"## {key}", "", "| | |", "|---|---|"]
            out += [f"| {_cell(k)} | {_cell(x)} |" for k, x in v.items()] + [""]
        elif isinstance(v, dict) and v and all(isinstance(x, dict) and all(_scalar(y) for y in x.values())
                                               for x in v.values()):
            cols = list(dict.fromkeys(c for x in v.values() for c in x))
            out += [f"## {key}", "", "| | " + " | ".join(_cell(c) for c in cols) + " |",
                    "|---|" + "---|" * len(cols)]
            out += ["| " + _cell(r) + " | " + " | ".join(_cell(x.get(c, "")) for c in cols) + " |"
                    for r, x in v.items()] + [""]
        else:
            out += [f"## {key}", "", "```json", json.dumps(v, indent=2, default=str), "```", ""]
    return "\n".join(out)


def _check_runs(runs) -> list[tuple[str, str, str, np.ndarray, np.ndarray]]:
    if not isinstance(runs, dict) or not runs:
        raise DiagnoseRrdError("runs is empty; pass {trial: {series: {channel: (t_s, values)}}}")
    items = []
    for trial, by_series in runs.items():
        if not isinstance(by_series, dict):
            raise DiagnoseRrdError(f"runs[{trial!r}] is not a dict series -> channels")
        for series, channels in by_series.items():
            if series not in SERIES:
                raise DiagnoseRrdError(f"runs[{trial!r}] has series {series!r}; use one of {', '.join(SERIES)}")
            if not isinstance(channels, dict):
                raise DiagnoseRrdError(f"runs[{trial!r}][{series!r}] is not a dict channel -> (t_s, values)")
            for channel, tv in channels.items():
                where = f"runs[{trial!r}][{series!r}][{channel!r}]"
                if not str(channel).strip("/"):
                    raise DiagnoseRrdError(f"{where}: empty channel name; name the channel")
                try:
                    t_s, values = tv
                    t = np.asarray(t_s, dtype=float)
                    v = np.asarray(values, dtype=float)
                except (TypeError, ValueError):
                    raise DiagnoseRrdError(f"{where} is not a pair (t_s, values) of numeric arrays") from None
                if t.ndim != 1 or v.ndim != 1:
                    raise DiagnoseRrdError(f"{where}: t_s {t.shape} and values {v.shape} must be 1-D arrays")
                if t.size != v.size:
                    raise DiagnoseRrdError(f"{where}: {t.size} times but {v.size} values; pass equal lengths")
                if not np.all(np.isfinite(t)):
                    raise DiagnoseRrdError(f"{where}: t_s contains NaN or inf; drop those samples")
                if t.size:
                    items.append((str(trial), str(channel), series, t, v))
    return items


def diagnosis_blueprint(runs) -> rrb.Blueprint:
    """Summary on the left; one tab per trial on the right with one time-series view per channel."""
    tabs = []
    for trial, by_series in runs.items():
        channels = list(dict.fromkeys(c for chans in by_series.values() for c in chans))
        views = [rrb.TimeSeriesView(name=str(c), origin=entity_path(trial, c)) for c in channels]
        tabs.append(rrb.Grid(*views, name=str(trial)) if views else rrb.TextDocumentView(name=str(trial)))
    return rrb.Blueprint(
        rrb.Horizontal(rrb.TextDocumentView(name="Summary", origin="/summary"), rrb.Tabs(*tabs),
                       column_shares=[1.0, 3.0]),
        rrb.TimePanel(state="collapsed"),
        collapse_panels=True,
    )


def write_diagnosis_rrd(path, runs: dict, *, application_id: str = "vtwin_diagnose", summary: dict | None = None,
                        blueprint: bool = True) -> Path:
    """Write recording, twin before and twin after of every trial into one ``.rrd`` file.

    Parameters
    ----------
    path : path-like
        ``.rrd`` written (parent folders created, overwritten if it exists).
    runs : dict
        ``runs[trial][series][channel] = (t_s, values)``: series in ``{"recorded", "before", "after"}``,
        ``t_s`` (s, finite) and ``values`` 1-D arrays of equal length (NaN values are written as
        given). Channels with no samples are skipped.
    application_id : str, optional
        Rerun application id.
    summary : dict or str, optional
        Logged as a static markdown ``TextDocument`` at ``/summary`` (see :func:`summary_markdown`).
    blueprint : bool, optional
        Store :func:`diagnosis_blueprint` as the file's default layout (default True).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    DiagnoseRrdError
        ``runs`` is empty or malformed (unknown series, mismatched lengths, non-finite times).
    """
    items = _check_runs(runs)
    text = None if summary is None else summary_markdown(summary)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(application_id, recording_id=str(uuid.uuid4()))
    if blueprint:
        rec.save(out, default_blueprint=diagnosis_blueprint(runs))
    else:
        rec.save(out)
    try:
        if text is not None:
            rr.log("/summary", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True, recording=rec)
        for trial, channel, series, t, v in items:
            ent = entity_path(trial, channel, series)
            name, color = SERIES[series]
            rr.log(ent, rr.SeriesLines(names=name, colors=[color]), static=True, recording=rec)
            rr.send_columns(ent, indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                            columns=rr.Scalars.columns(scalars=v), recording=rec)
        rec.flush()
    finally:
        rec.disconnect()
    return out


if __name__ == "__main__":  # timing of the 3 h case: python -m vtwin_viewer.diagnose_rrd [out.rrd]
    import sys
    import tempfile

    t = np.arange(0.0, 3 * 3600.0, 0.05)  # 3 h at 20 Hz
    rng = np.random.default_rng(0)
    y = np.sin(0.6 * t)
    chans = [f"P{i}_guide/acc_z" for i in range(40)]
    data = {s: {c: (t, y * (1.0 + 0.01 * k) + 0.01 * rng.standard_normal(t.size)) for k, c in enumerate(chans)}
            for s in SERIES}
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp()) / "diag3h.rrd"
    w0 = time.perf_counter()
    write_diagnosis_rrd(target, {"trial_A": data}, summary={"trial": "trial_A", "channels": len(chans)})
    print(f"{3 * len(chans)} series x {t.size} samples -> {target} ({target.stat().st_size / 1e6:.0f} MB) "
          f"in {time.perf_counter() - w0:.2f} s")
