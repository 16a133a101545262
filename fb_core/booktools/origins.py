"""Where each figure of the book comes from: its provenance record, written by
``display.show_figure`` as ``book/data/NAME.provenance.json`` beside its CSV ``NAME.csv``
(linked from the caption, next to the CSV link: a JSON file, since a comment line in a CSV
breaks CSV readers) and shown folded under the caption.

A record names

- the rung (profile) of the runs the figure draws, found from the runs themselves, never from
  the page's parameter: a run imported from a results bundle carries the bundle's profile and
  slice (``BUNDLE.json``), any other run is looked up among today's run ids of every rung of
  the ladder (no run id belongs to two rungs). A page of the default book is executed with
  ``profile=reduced`` and leads with the strongest rung it has (``analysis.rungs.lead_rung``),
  so the page's parameter is not the rung of its first figures. Figures drawn from rows that
  name no run (the claims' forest plots: a row per rung) take the rungs their rows name;
  figures computed on the page (exact SR, simulations) say what they compute;
- the results bundles the runs came from, with each one's code commit, date, the CPU it
  records or, for the bundles made before the manifest recorded the CPU, the one its measured
  sweep names (``experiments.profiles``, a slice's ``Throughput``), and the command that
  retrains its runs;
- the machine that drew the figure (CPU model and its AVX2 / AVX-512 / AMX flags,
  ``fb_core.machine``), the code commit and the environment lock;
- the command that regenerates exactly that figure: ``python cli.py figures --profile P --only
  PAGE``, the CLI's finest unit (a notebook: it redraws every figure of the page).

The page and the book's profile come from the kernel's environment (``build`` sets
``FB_BOOK_PAGE`` and ``FB_BOOK_PROFILE`` for each notebook it executes); a notebook run by hand
falls back to the page whose name starts the figure's and to the figure's own profile."""

from __future__ import annotations

import functools
import html
import os
import re

from fb_core.booktools import build

BOOK_PAGE_ENV = "FB_BOOK_PAGE"
BOOK_PROFILE_ENV = "FB_BOOK_PROFILE"
#: Where a figure's record is written, beside its CSV (NAME.csv).
SUFFIX = ".provenance.json"
#: What a CPU is said with when a bundle made before the manifest recorded it names none.
UNRECORDED = "not recorded"


def _e(text) -> str:
    return html.escape(str(text), quote=True)


def provenance_file(name: str) -> str:
    return f"{name}{SUFFIX}"


# ----------------------------------------------------------------------------- shared with the page records
def tidy_records(data) -> list[dict]:
    """Rows of a figure's data as plain dicts: a list of dicts, of dataclasses, or a DataFrame."""
    import dataclasses

    if hasattr(data, "to_dict") and hasattr(data, "columns"):  # pandas DataFrame
        return data.to_dict("records")
    out = []
    for r in data:
        if dataclasses.is_dataclass(r):
            r = dataclasses.asdict(r)
        out.append(dict(r))
    return out


def git_commit(root=build.ROOT) -> str:
    """The checkout's commit (12 hex digits), marked when tracked files were modified."""
    from fb_core.results.bundle import code_version

    v = code_version(root)
    if v["commit"] is None:
        return "unknown (not a git checkout, or git unavailable)"
    return v["commit"][:12] + (" (with uncommitted changes)" if v["dirty"] else "")


def lock_hash(root=build.ROOT) -> str:
    """The first 12 hex digits of the SHA-256 of environment.lock."""
    from fb_core.results.bundle import lock_hash as full_lock_hash

    return (full_lock_hash(root) or "none")[:12]


def bundle_order(name: str) -> tuple:
    """Ladder order, a rung's slices by number: reduced, extended, long-1, long-2, ..., long-10."""
    from fb_core.experiments.profiles import LADDER

    rung, _, number = name.removesuffix(".tar.gz").partition("-")
    return (LADDER.index(rung) if rung in LADDER else len(LADDER), int(number) if number.isdigit() else -1, name)


# ----------------------------------------------------------------------------- the page and its command
def page_of(name: str) -> str | None:
    """The book page a figure `name` is shown on: the page the build executes (FB_BOOK_PAGE),
    else the longest page name that starts the figure's (``continuous_returns_long_so_far``: the
    returns page), else None."""
    page = os.environ.get(BOOK_PAGE_ENV)
    if page:
        return page
    pages = [p for p in build.notebook_names() if name == p or name.startswith(p + "_")]
    return max(pages, key=len) if pages else None


def book_profile(default: str) -> str:
    """The profile the book's notebook was executed with (FB_BOOK_PROFILE), else `default`."""
    return os.environ.get(BOOK_PROFILE_ENV) or default


def figure_command(page: str | None, profile: str) -> str:
    """The CLI command that regenerates a figure of `page`: the notebook re-executed alone (the
    CLI's finest unit); every notebook where the page is not known."""
    return f"python cli.py figures --profile {profile}" + (f" --only {page}" if page else "")


# ----------------------------------------------------------------------------- the runs' rungs and bundles
@functools.lru_cache(maxsize=4)
def _ladder(backend) -> dict:
    """run id -> (rung, slice) over every rung of the ladder under today's code."""
    from fb_core.experiments.figures import profile_runs
    from fb_core.experiments.profiles import LADDER, get_profile
    from fb_core.experiments.slices import slice_of

    out = {}
    for rung in LADDER:
        prof = get_profile(rung)
        for req in profile_runs(prof, backend=backend):
            out.setdefault(req.run_id, (rung, slice_of(prof, req), tuple(req.claims)))
    return out


def rung_order(rung) -> tuple:
    from fb_core.experiments.profiles import LADDER

    return (LADDER.index(rung) if rung in LADDER else len(LADDER), str(rung))


def run_origins(run_ids, store=None) -> dict:
    """{run id: {rung, slice, bundle}}: the rung and slice of each run (its bundle's when it was
    imported from one, else today's run ids of the ladder's rungs; None: in no rung) and the
    bundle's provenance (BUNDLE.json; None: trained into this store)."""
    import json

    from fb_core.experiments import RunStore
    from fb_core.results.bundle import PROVENANCE_FILE

    store = RunStore.of(store)
    bundles = {}
    for rid in run_ids:
        bundle = None
        p = store.run_dir(rid) / PROVENANCE_FILE
        if p.is_file():
            try:
                bundle = json.loads(p.read_text(encoding="utf-8"))
            except ValueError:
                bundle = None
        bundles[rid] = bundle if isinstance(bundle, dict) else None
    ladder = {}
    if any(not (b or {}).get("profile") for b in bundles.values()):  # a run the ladder's run ids must place
        try:
            ladder = _ladder(store.backend)
        except (ValueError, TypeError, KeyError):  # a backend that cannot make the ladder's configs (tests' synthetic)
            ladder = {}
    out = {}
    for rid, bundle in bundles.items():
        rung, slice_name, _ = ladder.get(rid, (None, None, ()))
        if bundle and bundle.get("profile"):
            rung, slice_name = bundle["profile"], bundle.get("slice")
        out[rid] = {"rung": rung, "slice": slice_name, "bundle": bundle}
    return out


def claim_runs(rows, claim: int, store=None) -> list[dict]:
    """The rows of `rows` (run rows) whose run carries claim `claim` (``RunRequest.claims``)."""
    from fb_core.experiments import RunStore

    ladder = _ladder(RunStore.of(store).backend)
    return [r for r in rows if claim in ladder.get(r.get("run_id"), (None, None, ()))[2]]


def _measured_cpu(bundle_name: str) -> str | None:
    """The CPU named by the measured sweep that made a committed bundle: a profile's or a
    slice's ``Throughput.measured`` that is "the NAME slice's sweep" or "the NAME profile's
    sweep" and cites ``results/NAME.tar.gz`` (a slice that borrows another's rate names that
    one's bundle, not its own); None where no measurement is of that bundle."""
    from fb_core.experiments.profiles import LADDER, get_profile

    stem = bundle_name.removesuffix(".tar.gz")
    for rung in LADDER:
        prof = get_profile(rung)
        for t in [*prof.throughputs, *[s.throughput for s in prof.slices if s.throughput]]:
            m = t.measured
            if f"results/{bundle_name}" in m and (
                f"the {stem} slice's sweep" in m or f"the {stem} profile's sweep" in m
            ):
                cpu = re.search(r"\bon (?:a |an |this project's )(.+?), CONFIG_VERSION", m)
                if cpu:
                    return cpu.group(1)
    return None


def trained_on(bundle: dict) -> dict:
    """The CPU a bundle's runs were trained on, as far as it is recorded: {text, source, cpu}.
    The manifest's ``exported_on.cpu`` where the bundle records it (bundles exported since it
    does: its ``regenerate`` trains and exports on one machine), else the CPU its measured sweep
    names, else 'not recorded' with what the bundle does record (the device and the machine
    type)."""
    from fb_core.machine import cpu_text

    exported = bundle.get("exported_on") or {}
    if isinstance(exported.get("cpu"), dict):
        return {
            "text": cpu_text(exported["cpu"]),
            "source": "the bundle's manifest (the CPU it was exported on)",
            "cpu": exported["cpu"],
        }
    measured = _measured_cpu(str(bundle.get("bundle")))
    recorded = (
        f'the bundle itself records only the device "{", ".join(bundle.get("devices") or ["?"])}" and the '
        f'machine type "{exported.get("machine", "?")}"'
    )
    if measured:
        if "AVX" not in measured and "AMX" not in measured:
            measured += ", instruction-set flags not named"
        return {
            "text": measured,
            "source": "as the measured sweep that made the bundle names it, in "
            "fb_core/experiments/profiles.py; " + recorded,
            "cpu": None,
        }
    return {"text": UNRECORDED, "source": recorded, "cpu": None}


def bundle_entries(origins: dict) -> list[dict]:
    """The distinct bundles of `origins` (run_origins), ladder order, each with how many of
    the runs it holds and where its runs were trained (``trained_on``)."""
    seen = {}
    for o in origins.values():
        b = o["bundle"]
        if not b:
            continue
        e = seen.setdefault(
            b.get("bundle"),
            {
                "bundle": b.get("bundle"),
                "profile": b.get("profile"),
                "slice": b.get("slice"),
                "commit": (b.get("code") or {}).get("commit"),
                "dirty": (b.get("code") or {}).get("dirty"),
                "created": b.get("created"),
                "devices": b.get("devices"),
                "exported_on": b.get("exported_on"),
                "trained_on": trained_on(b),
                "regenerate": b.get("regenerate"),
                "runs": 0,
            },
        )
        e["runs"] += 1
    return sorted(seen.values(), key=lambda b: bundle_order(str(b["bundle"])))


def _rungs(ids, records, profile: str, computed: str | None, origins: dict) -> tuple[list[dict], str]:
    """The rungs a figure draws ([{rung, runs, slices}], ladder order) and how they were found."""
    known = {rid: o for rid, o in origins.items() if o["rung"]}
    if known:
        by: dict = {}
        for o in known.values():
            e = by.setdefault(o["rung"], {"rung": o["rung"], "runs": 0, "slices": set()})
            e["runs"] += 1
            if o["slice"]:
                e["slices"].add(o["slice"])
        rungs = [{**e, "slices": sorted(e["slices"], key=lambda s: (len(s), s))} for e in by.values()]
        how = "the runs drawn: the profile of the results bundle each came from, else today's run ids of each rung"
        if len(known) < len(ids):
            how += f"; {len(ids) - len(known)} run(s) in no rung of today's code"
        return sorted(rungs, key=lambda e: rung_order(e["rung"])), how
    named = [r.get("rung") for r in records if r.get("rung")]
    if named:
        rungs = [{"rung": r, "runs": None, "slices": []} for r in sorted(set(map(str, named)), key=rung_order)]
        return rungs, "the rungs the figure's rows name, a row per rung (the rows name no run)"
    if computed or not ids:
        return [], "the figure's rows, which name no run: computed on the page"
    return [{"rung": profile, "runs": len(ids), "slices": []}], (
        "the page, as it names it: the figure's runs are in no rung of today's code"
    )


def rung_text(rungs: list[dict], computed: str | None = None) -> str:
    """'long' / 'reduced, extended, long' / what a computed figure computes."""
    if not rungs:
        return computed or "none: computed on the page"
    return ", ".join(e["rung"] for e in rungs)


@functools.lru_cache(maxsize=1)
def _drawn_on() -> dict:
    import platform

    from fb_core.machine import cpu_info

    return {
        "cpu": cpu_info(),
        "python": platform.python_version(),
        "code": git_commit(),
        "environment_lock": lock_hash(),
    }


def figure_provenance(
    name: str, profile: str, records: list[dict], *, runs=None, computed: str | None = None, files=(), store=None
) -> dict:
    """The provenance record of figure `name` (module docstring): `records` are the rows it was
    drawn from (its CSV), `runs` the run rows behind it where those rows name no run (default:
    the records' run ids), `computed` what a figure drawn without runs of the store computes,
    `files` the data files written beside it. `profile` is what the page passed (the caption's
    rung where the runs name none)."""
    from datetime import datetime, timezone

    source = tidy_records(runs) if runs is not None else records
    ids = sorted({r["run_id"] for r in source if r.get("run_id")})
    origins = run_origins(ids, store)
    rungs, how = _rungs(ids, records, profile, computed, origins)
    page = page_of(name)
    built = book_profile(profile)
    bundles = bundle_entries(origins)
    rerun = []
    for b in bundles:
        rerun.append(b["regenerate"])
    here = sorted(
        {(o["rung"], o["slice"]) for o in origins.values() if not o["bundle"] and o["rung"]},
        key=lambda x: rung_order(x[0]),
    )
    for rung, sl in here:
        rerun.append(f"python cli.py sweep --profile {rung}" + (f" --slice {sl}" if sl else ""))
    seeds = sorted({r["seed"] for r in source if r.get("seed") is not None})
    steps = sorted({int(r["steps"]) for r in source if isinstance(r.get("steps"), (int, float))})
    cmd = figure_command(page, built)
    what = (
        "re-executes "
        + (f"the {page} page's notebook" if page else "every notebook")
        + " (the CLI's finest unit: every figure of the page is redrawn), after importing the committed results "
        f"bundles and training the {built} rung's missing runs"
    )
    if rungs and ids:
        what += f"; it draws this figure from the run store's {rung_text(rungs)} runs"
    return {
        "figure": name,
        "page": page,
        "files": [f"{name}.csv", *files],
        "rung": rung_text(rungs, computed),
        "rungs": rungs,
        "rungs_from": how,
        "caption_profile": profile,
        "book_profile": built,
        "computed": computed,
        "runs": len(ids),
        "run_ids": ids,
        "seeds": seeds,
        "steps": steps,
        "bundles": bundles,
        "trained_in_this_store": sum(1 for o in origins.values() if not o["bundle"]),
        "drawn_on": {**_drawn_on(), "executed": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")},
        "regenerate": {"figure": cmd, "what": what, "runs": rerun},
    }


def write(rec: dict) -> str:
    """Write `rec` as book/data/NAME.provenance.json; returns the file's name."""
    import json

    from fb_core.io import atomic_write_text

    build.DATA_DIR.mkdir(parents=True, exist_ok=True)
    fname = provenance_file(rec["figure"])
    atomic_write_text(build.DATA_DIR / fname, json.dumps(rec, indent=1))
    return fname


def link(name: str) -> str:
    """The link to a figure's provenance file, as the caption gives it beside the CSV's."""
    f = provenance_file(name)
    return f"<a class='fb-prov' data-kind='provenance' href='data/{_e(f)}'>{_e(f)}</a>"


def bundle_line(b: dict, runs: bool = True) -> str:
    """One bundle in words: name, runs, date, commit, the CPU that trained it, how to retrain it."""
    commit = str(b.get("commit") or "unknown")[:12] + (" (with uncommitted changes)" if b.get("dirty") else "")
    t = b.get("trained_on") or {}
    held = f": {b['runs']} of these runs" if runs and b.get("runs") else ""
    return (
        f"<code>{_e(b['bundle'])}</code>{held}, made {_e(b.get('created'))} by commit <code>{_e(commit)}</code>; "
        f"trained on: {_e(t.get('text', UNRECORDED))} ({_e(t.get('source', ''))}); "
        f"retrain: <code>{_e(b.get('regenerate'))}</code>"
    )


def figure_html(rec: dict) -> str:
    """The record folded under the caption: its summary line names the rung, the bundles, the
    command and the file; the list under it the rest."""
    from fb_core.machine import cpu_text

    rungs = rec["rungs"]
    if rungs:
        counts = [
            f"{e['rung']}"
            + (f", {e['runs']} run{'s' if e['runs'] != 1 else ''}" if e["runs"] else "")
            + (f", slice{'s' if len(e['slices']) != 1 else ''} {', '.join(e['slices'])}" if e["slices"] else "")
            for e in rungs
        ]
        rung = f"the {rungs[0]['rung']} rung" if len(rungs) == 1 else "the rungs " + rung_text(rungs)
        detail = "; ".join(counts)
    else:
        rung, detail = rec["rung"], "none: no run of the run store"
    n = len(rec["bundles"])
    src = (
        f", from {n} results bundle{'s' if n != 1 else ''}"
        if n
        else ", trained into this run store"
        if rec["runs"]
        else ""
    )
    # one short line (the rung, and the file); the command, bundles and machine folded under it
    summary = f"<b>Provenance</b>: {_e(rung)}{_e(src)}; {link(rec['figure'])}"
    items = [("rung", _e(detail) + f" <small>(found from {_e(rec['rungs_from'])})</small>")]
    if rec["computed"]:
        items.append(("computed", _e(rec["computed"])))
    if n:
        items.append(("runs from", "<ul>" + "".join(f"<li>{bundle_line(b)}</li>" for b in rec["bundles"]) + "</ul>"))
    if rec["trained_in_this_store"] and rec["runs"]:
        items.append(
            (
                "trained into this store",
                f"{rec['trained_in_this_store']} run(s), imported from no bundle "
                "(their summaries record the device only); retrain: "
                + ", ".join(
                    f"<code>{_e(c)}</code>"
                    for c in rec["regenerate"]["runs"]
                    if c.startswith("python cli.py sweep") and "&&" not in c
                ),
            )
        )
    d = rec["drawn_on"]
    items.append(
        (
            "drawn on",
            f"{_e(cpu_text(d['cpu']))}, Python {_e(d['python'])}, git commit "
            f"<code>{_e(d['code'])}</code>, environment.lock sha256 <code>{_e(d['environment_lock'])}</code>, "
            f"{_e(d['executed'])}",
        )
    )
    items.append(("regenerate", f"<code>{_e(rec['regenerate']['figure'])}</code>: {_e(rec['regenerate']['what'])}"))
    body = "".join(f"<li><b>{k}</b>: {v}</li>" for k, v in items)
    return (
        f"<details class='fb-figprov' data-rungs='{_e(','.join(e['rung'] for e in rungs))}'>"
        f"<summary>{summary}</summary><ul>{body}</ul></details>"
    )
