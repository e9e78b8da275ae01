"""`wiiarm replay LOG`: feed a recorded log's inputs and parameter changes
through the native build of the same firmware code and compare tick by tick
with what the device did. `--set ik.lambda=0.2` shows what another setting
would have done. `wiiarm tune-offline LOG --sweep lambda=0.02:1.0` replays
over a range of values and tabulates the trade-off.

Everything is checked before the first replay runs: the log (every line;
errors read LOG:LINE: reason), its parameter values, each --set and --sweep
value against the parameter table the log carries (the recording device's
own ranges), and that the --plot file can be written."""

import json
import shutil
import textwrap

from wiiarm import replay
from wiiarm.armfile import load_arm
from wiiarm.cli import UserError
from wiiarm.logfile import params_over_time, read_log
from wiiarm.paths import ARMS_DIR


def _check_arm(log):
    """A log for an arm (or DH table) this checkout does not have is refused."""
    header = log.header
    where = log.where(log.header_line)
    name = header["arm"]
    path = ARMS_DIR / f"{name}.toml"
    if not path.exists():
        raise UserError(f"{where}: the log was recorded on arm {name!r}, which is not in {ARMS_DIR}")
    arm = load_arm(path)
    if header["dh_hash"] != f"{arm.dh_hash:08x}":
        raise UserError(f"{where}: the log's DH table ({header['dh_hash']}) is not the one of "
                        f"arms/{name}.toml ({arm.dh_hash:08x}): it was recorded with other kinematics")
    if header["joints"] != len(arm.joints):
        raise UserError(f"{where}: the log has {header['joints']} joints, arms/{name}.toml has "
                        f"{len(arm.joints)}")
    return arm


def _prepare(args):
    """The log, its arm and its parameter table, all checked."""
    log = read_log(args.log)
    arm = _check_arm(log)
    table = replay.table_for(log, log.header["arm"])
    replay.check_log_values(log, table)
    replay.replayable_from(log.ticks, log)
    return log, arm, table


def _check_plot(path):
    if path:
        from wiiarm import plots  # matplotlib: only when asked for
        plots.check_output(path)


def _replay(args):
    if args.tolerance is not None and not args.tolerance >= 0:
        raise UserError(f"--tolerance {args.tolerance}: expected a number >= 0")
    _check_plot(args.plot)
    log, arm, table = _prepare(args)
    header, ticks, events = log
    overrides = replay.parse_sets(args.set, table)
    result = replay.replay(header, ticks, events, overrides, log=log)
    recorded = result.recorded_part(ticks)
    replayed = result.free_part()
    diff = replay.compare(recorded, replayed)
    m_rec, m_rep = replay.metrics(recorded), replay.metrics(replayed)
    if args.json:
        print(json.dumps({"compare": diff, "recorded": vars(m_rec), "replayed": vars(m_rep),
                          "errors": result.errors, "free_from": result.free_from}))
    else:
        label = "replayed" + (" (" + ", ".join(f"{k}={v}" for k, v in overrides.items()) + ")"
                              if overrides else "")
        print(f"log {args.log}: {len(ticks)} ticks, arm {header['arm']}, firmware {header.get('firmware')}")
        if result.free_from > 1:
            print(f"held on the recorded pose for the first {result.free_from} ticks "
                  f"({(ticks[result.free_from]['t_ms'] - ticks[0]['t_ms']) / 1000:.2f} s), until the "
                  "device state is known (connection, mode change, hold release or re-center)")
        print(f"{'':24s}{replay.Metrics.HEADER}")
        print(f"{'recorded':24s}{m_rec.row()}")
        print(f"{label[:24]:24s}{m_rep.row()}")
        if not overrides:
            print(f"largest difference over {diff['ticks']} ticks: q {diff['max_q_diff']:.3g}, "
                  f"end effector {diff['max_ee_diff_m'] * 1000:.3g} mm")
    if args.plot:
        from wiiarm import plots
        # The whole recording, with the replay over the part it ran free.
        plots.plot_session(ticks, arm, args.plot, f"replay of {args.log}", other=replayed,
                           other_label="replay", events=events,
                           params=params_over_time(header, events),
                           held_until_tick=result.free_from if result.free_from > 1 else None,
                           unit_of={name: table.unit(name) for name in table.names()})
        print(f"wrote {args.plot}")
    if not overrides and args.tolerance is not None and diff["max_q_diff"] > args.tolerance:
        print(f"replay differs from the recording by more than {args.tolerance}")
        return 1
    return 0


def _tune_offline(args):
    from wiiarm import tuning
    _check_plot(args.plot)
    log, arm, table = _prepare(args)
    header, ticks, events = log
    name, values = replay.parse_sweep(args.sweep, table)
    free_from = replay.replayable_from(ticks, log)
    recorded = ticks[free_from:]   # the part every replay is compared on
    stress = tuning.find_stress(recorded, arm, header, events, t0_ms=ticks[0]["t_ms"])
    say = (lambda *a: None) if args.json else print
    say(f"log {args.log}: {len(ticks)} ticks; sweeping {name} over {len(values)} values")
    if stress:
        say(f"stress: {stress.summary()}; the suggestion is based on these only:")
        shown = 10
        for st in stress.stretches[:shown]:
            say(f"  {st.describe()}")
        if len(stress.stretches) > shown:
            say(f"  ... and {len(stress.stretches) - shown} more (--json lists them all, --plot draws them)")
    say(f"{'':10s}{'whole log':^42s}   {'stress stretches':^16s}")
    say(f"{name:>10s}{replay.Metrics.HEADER}     rms mm   osc/s")
    rows, stress_rows = [], []
    for v in values:
        result = replay.replay(header, ticks, events, {name: v}, log=log)
        run = result.free_part()
        m = replay.metrics(run)
        rows.append((v, m))
        line = f"{v:10.4g}{m.row()}"
        if stress:
            err, osc = tuning.stress_metrics(run, stress.mask)
            stress_rows.append((v, err, osc))
            line += f"  {err:9.2f} {osc:7.2f}"
        else:
            line += f"  {'-':>9s} {'-':>7s}"
        say(line)
    suggestion = tuning.suggest(stress_rows) if stress else None
    if suggestion is not None:
        v = suggestion.value
        err, osc = next((e, o) for x, e, o in stress_rows if x == v)
        shaky = [f"{x:.4g}" for x, _, o in stress_rows if o > suggestion.threshold]
        say(f"suggestion: {name} = {v:.4g}: calm on the stress stretches ({osc:.2f} reversals per "
            f"joint per second, accepted up to {suggestion.threshold:.2f}) with the lowest tracking "
            f"error there ({err:.1f} mm, within {tuning.ERROR_TOLERANCE_MM:g} mm of the best calm "
            "value)" + (f"; {', '.join(shaky)} oscillate there" if shaky else ""))
        if suggestion.note:
            say(f"note: {suggestion.note}")
        say(f"set it with: wiiarm set {name} {v:.4g}")
    else:
        for paragraph in tuning.no_stress_message(stress, name).split("\n"):
            say(textwrap.fill(paragraph, width=max(40, min(100, shutil.get_terminal_size().columns))))
    if args.plot:
        from wiiarm import plots
        plots.plot_tradeoff(name, rows, stress_rows, suggestion, stress, recorded, ticks[0]["t_ms"],
                            args.plot, f"tune-offline {args.log}: {name}")
        say(f"wrote {args.plot}")
    if args.json:
        out = {"parameter": name, "values": [],
               "stress": stress.as_dict() | {"found": bool(stress)},
               "suggestion": suggestion.as_dict() if suggestion is not None else None}
        for k, (v, m) in enumerate(rows):
            row = {"value": v, **vars(m)}
            if stress:
                row["stress_rms_error_mm"], row["stress_oscillation"] = stress_rows[k][1:]
            out["values"].append(row)
        print(json.dumps(out))
    return 0


def register(sub):
    p = sub.add_parser("replay", help="replay a telemetry log through the native firmware code",
                       description=__doc__)
    p.add_argument("log")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="replay with another parameter value (e.g. lambda=0.2); repeatable")
    p.add_argument("--plot", help="write a PNG: recorded vs replayed paths and joints")
    p.add_argument("--json", action="store_true")
    p.add_argument("--tolerance", type=float, default=None,
                   help="exit 1 if a joint differs by more than this (rad/m)")
    p.set_defaults(func=_replay)

    t = sub.add_parser("tune-offline", help="replay a log over a range of a parameter",
                       description="Replays LOG for each value of a parameter and reports tracking "
                                   "error, lag, limit hits, joint speed and oscillation, over the whole "
                                   "log and over the stretches that stress the solver (target out of "
                                   "reach, near-singular poses, joints at limits, limited steps). The "
                                   "suggestion comes from those stretches only: the calm value that "
                                   "tracks best. A log without any gets no suggestion, but what to "
                                   "record instead.")
    t.add_argument("log")
    t.add_argument("--sweep", required=True, metavar="NAME=LO:HI[:COUNT]",
                   help="e.g. lambda=0.02:1.0:8 or ctl.hz=50:500:4 (geometric spacing; integers "
                        "for an int parameter)")
    t.add_argument("--plot", help="write the trade-off: tracking error against oscillation per "
                                  "value (the suggestion marked), and the stress stretches used")
    t.add_argument("--json", action="store_true", help="only a JSON object: values, stress, suggestion")
    t.set_defaults(func=_tune_offline)
