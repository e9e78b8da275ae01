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
                           held_until_tick=result.free_from if result.free_from > 1 else None)
        print(f"wrote {args.plot}")
    if not overrides and args.tolerance is not None and diff["max_q_diff"] > args.tolerance:
        print(f"replay differs from the recording by more than {args.tolerance}")
        return 1
    return 0


def _tune_offline(args):
    log, _, table = _prepare(args)
    header, ticks, events = log
    name, values = replay.parse_sweep(args.sweep, table)
    print(f"log {args.log}: {len(ticks)} ticks; sweeping {name} over {len(values)} values")
    print(f"{name:>10s}{replay.Metrics.HEADER}")
    rows = []
    for v in values:
        result = replay.replay(header, ticks, events, {name: v}, log=log)
        m = replay.metrics(result.free_part())
        rows.append((v, m))
        print(f"{v:10.4g}{m.row()}")
    # A suggestion, not a verdict: the smallest tracking error among values
    # whose jitter is within 1.5x of the calmest one.
    calm = min(m.oscillation for _, m in rows)
    ok = [(v, m) for v, m in rows if m.oscillation <= 1.5 * calm + 0.05]
    best = min(ok, key=lambda vm: vm[1].rms_error_mm)
    print(f"suggestion: {name} = {best[0]:.4g} (lowest tracking error without extra oscillation); "
          f"set it with: wiiarm set {name} {best[0]:.4g}")
    if args.json:
        print(json.dumps([{"value": v, **vars(m)} for v, m in rows]))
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
                                   "error, lag, limit hits, joint speed and oscillation.")
    t.add_argument("log")
    t.add_argument("--sweep", required=True, metavar="NAME=LO:HI[:COUNT]",
                   help="e.g. lambda=0.02:1.0:8 or ctl.hz=50:500:4 (geometric spacing; integers "
                        "for an int parameter)")
    t.add_argument("--json", action="store_true")
    t.set_defaults(func=_tune_offline)
