"""``gnc campaign MISSION.gn``: the fault-injection matrix of the paper's Section V.A, and experiments.

The nominal run first (its duration spreads the injection times), then every sensor failed and
degraded at ``--times`` times, in a local process pool (``--workers``) or on a Dask cluster
(``--dask SCHEDULER_ADDRESS``).  ``--seeds N`` flies every case with N seeds (Monte Carlo: rates
with 95 % Wilson intervals, detection latencies, false alarms), ``--faults K`` combines K faults,
``--sweep`` finds by bisection the injection times where the outcome changes.  ``--out DIR``
keeps every finished case (``--resume`` continues), ``--report`` writes an HTML page.

Prints the table (sensor, mode, t, outcome, goal reached, safed-by, corridor ok) or, with
``--format json``, ``{"file", "seed", "times", "rows", ...}``.  Exit 0 when every run ended
(completed or safed), 3 when some run hit the simulation budget, 130 when interrupted (SIGINT;
143 for SIGTERM) after keeping every finished case.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time

from gnc import exit_codes
from gnc.diagnostics import Diagnostic, GncError


def add_arguments(p) -> None:
    """The command's options (called by :mod:`gnc.cli`)."""
    p.add_argument("file", help="a .gn goal network")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--times", type=int, default=5, help="injection times per sensor and mode")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: CPU count)")
    p.add_argument("--dask", metavar="SCHEDULER_ADDRESS", help="run on a Dask cluster (needs dask.distributed)")
    p.add_argument("--format", choices=["text", "json"], default="text")
    p.add_argument("--max-time", type=float, default=600.0, metavar="SECONDS",
                   help="simulated-time budget of each run")
    p.add_argument("--out", metavar="DIR", help="keep every finished case in this folder (a results store)")
    p.add_argument("--resume", action="store_true", help="continue the campaign in --out: run only what is missing")
    p.add_argument("--seeds", type=int, default=1, metavar="N",
                   help="Monte Carlo: fly every case with N seeds (SEED .. SEED+N-1)")
    p.add_argument("--faults", type=int, default=1, metavar="K",
                   help="combine K faults on distinct sensors at increasing times (every ordered K-tuple)")
    p.add_argument("--sensors", metavar="A,B", help="only these sensors (default: every sensor of the mission)")
    p.add_argument("--modes", metavar="M,N",
                   help="fault modes, each with an optional severity: fail,drift(0.05) or 'all' "
                        "(default: fail,degrade, the paper's matrix)")
    p.add_argument("--sweep", action="store_true",
                   help="fault-time sweep: find by bisection every injection time where the outcome changes")
    p.add_argument("--sweep-step", type=float, default=1.0, metavar="SECONDS", help="the sweep's first grid")
    p.add_argument("--resolution", type=float, default=0.1, metavar="SECONDS",
                   help="bisect the sweep's boundaries down to this width")
    p.add_argument("--scenario", metavar="FILE.json",
                   help="sample a counterexample's unsafe timing (gnc check --scenario): each degradation at "
                        "--times places in its location, --seeds each; rates of reaching the unsafe region")
    p.add_argument("--report", nargs="?", const="", metavar="FILE.html",
                   help="write a self-contained HTML report (default: DIR/report.html with --out)")


def _err(message: str, help: str | None = None, code: str = "RT020") -> GncError:
    return GncError(Diagnostic(code, message, help=help))


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that the campaign stops like on SIGINT."""


def _names(text: str | None, known, what: str) -> tuple[str, ...]:
    from gnc.diagnostics import did_you_mean

    if text is None:
        return tuple(known)
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    bad = [n for n in names if n not in known]
    if bad or not names:
        raise _err(f"unknown {what} {bad[0]!r}" if bad else f"--{what}s needs at least one name",
                   help=(did_you_mean(bad[0], known) if bad else None) or f"{what}s are {', '.join(known)}")
    return names


def _modes(text: str | None, known, default) -> tuple[str, ...]:
    """``--modes``: mode specs checked by the injection parser (``RT002``/``RT007`` on a bad one)."""
    from gnc.runtime.campaign import parse_mode

    if text is None:
        return tuple(m for m in default if m in known)
    if text.strip() == "all":
        return tuple(known)
    specs = tuple(m.strip() for m in _split_top(text) if m.strip())
    if not specs:
        raise _err("--modes needs at least one mode", help=f"modes are {', '.join(known)}")
    for spec in specs:
        try:
            parse_mode(spec)
        except GncError as err:
            raise GncError([Diagnostic(d.code, d.message.replace(f" in 's_{spec}@t=0'", " in --modes"), help=d.help)
                            for d in err.diagnostics]) from None
    return specs


def _split_top(text: str) -> list[str]:
    """Split on commas outside parentheses (``drift(0.02),fail``)."""
    out, depth, cur = [], 0, ""
    for ch in text:
        depth += ch == "("
        depth -= ch == ")"
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
        else:
            cur += ch
    return out + [cur]


def run(args) -> int:
    from gnc import __version__
    from gnc.pipeline import analyse_file
    from gnc.runtime.campaign import PAPER_MODES, Case, Progress, Runner, campaign_cases, fault_modes, injection_times
    from gnc.runtime.executive import prepare

    for name in ("times", "seeds", "faults"):
        if getattr(args, name) < 1:
            raise _err(f"--{name} must be >= 1, got {getattr(args, name)}")
    if args.workers is not None and args.workers < 1:
        raise _err(f"--workers must be >= 1, got {args.workers}")
    from gnc.commands.run import check_flight_options

    check_flight_options(args.seed, args.max_time)
    if args.sweep and (not args.sweep_step > 0 or not args.resolution >= 0.01):
        raise _err("--sweep-step must be > 0 s and --resolution >= 0.01 s")
    if args.sweep and args.faults > 1:
        raise _err("--sweep varies one fault's time; it cannot be combined with --faults")
    if args.scenario and (args.sweep or args.faults > 1):
        raise _err("--scenario gives the faults; it cannot be combined with --sweep or --faults")
    if args.resume and not args.out:
        raise _err("--resume needs --out DIR (the folder to continue)")
    if args.report == "" and not args.out:
        raise _err("--report needs a file name without --out", help="--report report.html, or --out DIR --report")
    if args.dask is not None:
        try:
            import dask.distributed  # noqa: F401
        except ImportError:
            raise GncError(Diagnostic("RT021", "--dask needs the 'dask[distributed]' package, which is not installed",
                                      help="pip install 'dask[distributed]', or run without --dask "
                                           "(a local process pool)")) from None
    report = analyse_file(args.file)
    mission = prepare(report)  # validates the mission before any worker starts
    scenario = None
    if args.scenario:
        from gnc.runtime.scenario import load_scenario

        scenario, warnings = load_scenario(args.scenario, args.file)
        if warnings:
            from gnc.diagnostics import render_all

            print(render_all(warnings), file=sys.stderr)
    sensors = _names(args.sensors, mission.sensor_names, "sensor")
    modes = _modes(args.modes, fault_modes(), PAPER_MODES)
    if args.faults > len(sensors):
        raise _err(f"--faults {args.faults} needs {args.faults} distinct sensors; the campaign has {len(sensors)}")

    store = None
    if args.out:
        from gnc.runtime.store import Store, file_sha256

        options = {k: getattr(args, k) for k in ("seed", "times", "max_time", "seeds", "faults", "sweep")}
        if args.scenario:
            from gnc.runtime.store import file_sha256 as _h

            options["scenario"] = _h(args.scenario)
        options["sensors"] = list(sensors)
        options["modes"] = list(modes)
        if args.sweep:
            options.update(sweep_step=args.sweep_step, resolution=args.resolution)
        manifest = {"mission": {"file": os.path.basename(args.file), "sha256": file_sha256(args.file)},
                    "gnc_version": __version__, "seed": args.seed,
                    "seeds": list(range(args.seed, args.seed + args.seeds)), "options": options}
        store = Store(args.out, manifest, resume=args.resume)
        store.open()

    old_term = signal.getsignal(signal.SIGTERM)

    def on_term(signum, frame):
        raise _Terminated()

    in_main = _is_main_thread()
    if in_main:
        signal.signal(signal.SIGTERM, on_term)
    progress = Progress()
    wall0 = time.perf_counter()
    runner = Runner(report, args.seed, args.max_time, args.workers, args.dask, store, progress,
                    region=scenario["region"] if scenario is not None else None)
    fractions = None
    out: dict = {"file": args.file, "seed": args.seed}
    sweep_result = None
    interrupted = None
    try:
        try:
            nominals = runner.run([Case(None, None, None, (), s) for s in _seed_list(args)])
            nominal = nominals[0]
            times = injection_times(nominal.t_end, args.times)
            out["times"] = list(times)
            if scenario is not None:
                from gnc.runtime.scenario import sample_cases

                cases, fractions = sample_cases(mission, scenario, args.times,
                                                [s for s in _seed_list(args) if s is not None] or [args.seed],
                                                args.max_time)
                rows = nominals + runner.run(cases)
            elif args.sweep:
                from gnc.runtime.experiments import sweep

                events = _event_times(mission, args.seed, args.max_time)
                sweep_result = sweep(runner, sensors, modes, nominal.t_end, args.sweep_step, args.resolution,
                                     events, seed=args.seed)
                rows = nominals + sweep_result.rows
            else:
                from gnc.runtime.experiments import combination_cases, seeded

                base = (campaign_cases(sensors, times, modes) if args.faults == 1
                        else combination_cases(sensors, modes, times, args.faults))
                rows = nominals + runner.run(seeded(base, args.seed, args.seeds) if args.seeds > 1 else base)
        except (KeyboardInterrupt, _Terminated) as exc:
            interrupted = exc
            runner.close(terminate=True)
        else:
            runner.close()
    finally:
        runner.close(terminate=True)
        if in_main:
            signal.signal(signal.SIGTERM, old_term)
        if store is not None:
            try:
                table = store.write_table()
            finally:
                store.close()
            for note in store.notes:
                print(f"gnc: note: {note}", file=sys.stderr)
    if interrupted is not None:
        kept = len(store.rows) if store is not None else 0
        where = (f"{kept} finished cases kept in {args.out}; run again with --resume to finish"
                 if store is not None else "finished cases were not kept (no --out DIR)")
        print(f"gnc: campaign interrupted: {where}", file=sys.stderr)
        return 143 if isinstance(interrupted, _Terminated) else 130
    wall = time.perf_counter() - wall0
    summary = None
    if args.seeds > 1:
        from gnc.runtime.experiments import summarize

        summary = summarize(rows)
    if args.report is not None:
        from gnc.runtime.report import write_report

        path = args.report or os.path.join(args.out, "report.html")
        write_report(path, args.file, mission, rows, summary=summary, sweep=sweep_result, seed=args.seed,
                     max_time=args.max_time)
        out["report"] = path
    ran = runner.ran
    sampled = _scenario_summary(rows[len(rows) - len(fractions):], fractions, scenario) if fractions else None
    if args.format == "json":
        out.update(wall_time=round(wall, 3), runs=len(rows), flown=ran, rows=[r.to_json() for r in rows])
        if sampled is not None:
            out["scenario"] = sampled
        if summary is not None:
            out["summary"] = summary
        if sweep_result is not None:
            out["sweep"] = sweep_result.to_json()
        if store is not None:
            out["out"] = args.out
            out["table"] = str(table)
        print(json.dumps(out, indent=2))
    else:
        if sampled is not None:
            sys.stdout.write(_scenario_text(sampled) + "\n")
        elif sweep_result is not None:
            from gnc.runtime.experiments import sweep_text

            sys.stdout.write(sweep_text(sweep_result) + "\n")
        elif summary is not None:
            from gnc.runtime.experiments import summary_text

            sys.stdout.write(summary_text(summary) + "\n")
        else:
            sys.stdout.write(table_text(rows) + "\n")
        simulated = sum(r.t_end for r in rows)
        resumed = f" ({len(rows) - ran} from the store)" if store is not None and ran < len(rows) else ""
        print(f"{len(rows)} runs{resumed}, {simulated:.0f} s simulated in {wall:.1f} s wall"
              + (f"; table {table}" if store is not None else "")
              + (f"; report {out['report']}" if "report" in out else ""))
    return exit_codes.INCONCLUSIVE if any(r.outcome == "timeout" for r in rows) else exit_codes.OK


def _scenario_summary(rows, fractions, scenario) -> dict:
    """Rates of reaching the scenario's unsafe region, per placement and overall (Wilson 95 %)."""
    from gnc.runtime.experiments import wilson

    per: dict[float, list] = {}
    for r, f in zip(rows, fractions):
        per.setdefault(f, []).append(r)
    places = []
    for f, rs in per.items():
        k = sum(r.reached is not None for r in rs)
        places.append({"fraction": f, "injections": list(rs[0].injections), "runs": len(rs), "reached": k,
                       "rate": k / len(rs), "ci95": list(wilson(k, len(rs)))})
    k = sum(r.reached is not None for r in rows)
    return {"region": scenario["region"], "placements": places, "runs": len(rows), "reached": k,
            "rate": k / len(rows) if rows else 0.0, "ci95": list(wilson(k, len(rows)))}


def _scenario_text(s: dict) -> str:
    where = " & ".join(f"{k}={v}" for k, v in s["region"]["locations"].items())
    lines = [f"unsafe region ({where}):"]
    for p in s["placements"]:
        lines.append(f"  at {p['fraction']:.0%} of its location ({', '.join(p['injections']) or 'no fault'}): "
                     f"reached {p['reached']}/{p['runs']}  95% CI [{p['ci95'][0]:.2f}, {p['ci95'][1]:.2f}]")
    lines.append(f"overall: reached in {s['reached']} of {s['runs']} flights ({s['rate']:.0%}, 95% CI "
                 f"[{s['ci95'][0]:.2f}, {s['ci95'][1]:.2f}])")
    return "\n".join(lines)


def _is_main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def _seed_list(args) -> list[int | None]:
    return [None] if args.seeds == 1 else list(range(args.seed, args.seed + args.seeds))


def _event_times(mission, seed: int, max_time: float) -> list[float]:
    """Times of the nominal run's group boundaries (elaborations, starts, achievements)."""
    from gnc.runtime.executive import ExecutiveConfig

    result = mission.fly((), seed=seed, config=ExecutiveConfig(max_time=max_time))
    kinds = {"elaborate", "start", "achieve", "tactic", "reelaborate"}
    return sorted({round(e.t, 2) for e in result.events if e.kind in kinds and e.t > 0})


def table_text(rows) -> str:
    """The campaign table, fixed-width."""
    head = ("sensor", "mode", "t (s)", "outcome", "reached", "safed by", "t safe", "corridor", "locations")
    body = []
    for r in rows:
        body.append((
            _inj_field(r, 0) if len(r.injections) > 1 else (r.sensor or "-"),
            _inj_field(r, 1) if len(r.injections) > 1 else (r.mode or "nominal"), _t_text(r), r.outcome, r.site or "-",
            r.safed_by or "-", "-" if r.t_fail is None else f"{r.t_fail:.1f}", "ok" if r.corridor_ok else "LEFT",
            " > ".join(r.locations),
        ))
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths)).rstrip() for b in body]
    return "\n".join(lines)


def _inj_field(r, k: int) -> str:
    from gnc.runtime.faults import parse_injection

    parts = [parse_injection(i) for i in r.injections]
    return ",".join(p.sensor if k == 0 else p.mode for p in parts)


def _t_text(r) -> str:
    if r.t is None:
        return "-"
    if len(r.injections) > 1:
        return ",".join(i.rsplit("=", 1)[-1] for i in r.injections)
    return f"{r.t:g}"
